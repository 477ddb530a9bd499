//! The engine's view of a scenario. Python validates the user's scenario first; the engine
//! checks again what it relies on, so that a bad request is an error, never a panic.

use serde::Deserialize;

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum SpeedModel {
    Fixed,
    Uniform,
    UniformPerDecision,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum InitialHeading {
    Uniform,
    Spread,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Launch {
    Bs,
    Uniform,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum BoundaryRule {
    Resample,
    Reflect,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum DecisionEvery {
    Period,
    Increment,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum NeighborRange {
    Comm,
    Sensing,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum PredictMoves {
    All,
    Neighbors,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum PredictBoundary {
    Straight,
    Clip,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum NextHopTie {
    Nearest,
    LowestIndex,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum LastContactPoint {
    LinkBreak,
    NeighborPosition,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Info {
    Sensed,
    Component,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum TargetStart {
    Zero,
    Fixed,
    Uniform,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Detection {
    Exact,
    IncrementEnd,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum ImmediateCheck {
    Instant,
    IncrementEnd,
}

/// Every parameter of a mission, as the engine uses it (ranges already on the ground).
/// Field meanings and units are documented on the Python `Scenario`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    pub planner: String,
    pub drones: usize,
    pub area_side: f64,
    pub mission_time: f64,
    pub speed: f64,
    pub sensing_range: f64,
    pub comm_range: f64,
    pub bs_range: f64,
    pub decision_period: f64,
    pub time_step: f64,
    pub steps_per_decision: u32,
    pub speed_model: SpeedModel,
    pub initial_heading: InitialHeading,
    pub launch: Launch,
    pub boundary_rule: BoundaryRule,
    pub boundary_resets_timer: bool,
    pub decision_every: DecisionEvery,
    pub coverage_neighbor_range: NeighborRange,
    pub repulsion_gain: f64,
    pub predict_moves: PredictMoves,
    pub predict_boundary: PredictBoundary,
    pub next_hop_tie: NextHopTie,
    pub last_contact_point: LastContactPoint,
    pub info: Info,
    pub target_start: TargetStart,
    pub target_start_time: f64,
    pub detection: Detection,
    pub immediate_check: ImmediateCheck,
    /// `hybrid` planner: weight of the coverage heading in [0, 1] (1: coverage, 0: connectivity).
    #[serde(default = "default_hybrid_weight")]
    pub hybrid_weight: f64,
    /// `random_direction` planner: probability of a new uniform heading at each decision.
    #[serde(default)]
    pub random_turn_probability: f64,
}

fn default_hybrid_weight() -> f64 {
    0.5
}

impl Config {
    /// Parse the JSON the Python layer sends, and check it.
    pub fn from_json(text: &str) -> Result<Self, String> {
        let cfg: Config = serde_json::from_str(text).map_err(|e| format!("engine configuration: {e}"))?;
        cfg.validate()?;
        Ok(cfg)
    }

    pub fn validate(&self) -> Result<(), String> {
        let pos = [
            ("area_side", self.area_side),
            ("mission_time", self.mission_time),
            ("speed", self.speed),
            ("sensing_range", self.sensing_range),
            ("comm_range", self.comm_range),
            ("bs_range", self.bs_range),
            ("decision_period", self.decision_period),
            ("time_step", self.time_step),
        ];
        for (name, v) in pos {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{name}: `{v}` must be a finite number > 0"));
            }
        }
        if !(self.repulsion_gain.is_finite() && self.repulsion_gain >= 0.0) {
            return Err(format!("repulsion_gain: `{}` must be finite and >= 0", self.repulsion_gain));
        }
        if !(self.target_start_time.is_finite() && self.target_start_time >= 0.0) {
            return Err(format!("target_start_time: `{}` must be finite and >= 0", self.target_start_time));
        }
        if !(self.hybrid_weight.is_finite() && (0.0..=1.0).contains(&self.hybrid_weight)) {
            return Err(format!("hybrid_weight: `{}` must be a number in [0, 1]", self.hybrid_weight));
        }
        if !(self.random_turn_probability.is_finite() && (0.0..=1.0).contains(&self.random_turn_probability)) {
            return Err(format!(
                "random_turn_probability: `{}` must be a probability in [0, 1]",
                self.random_turn_probability
            ));
        }
        if self.drones == 0 {
            return Err("drones: `0` must be at least 1".into());
        }
        if self.steps_per_decision == 0 {
            return Err("steps_per_decision: must be at least 1".into());
        }
        let k = self.decision_period / self.time_step;
        if (k - self.steps_per_decision as f64).abs() > 1e-6 * k.max(1.0) {
            return Err(format!(
                "decision_period: `{}` s is not {} x time_step `{}` s",
                self.decision_period, self.steps_per_decision, self.time_step
            ));
        }
        if self.speed * self.time_step >= self.area_side {
            return Err("speed: one step is longer than the area side".into());
        }
        crate::planners::PlannerKind::from_name(&self.planner)?;
        Ok(())
    }

    /// Number of increments in the mission; the last one is cut at `mission_time`.
    pub fn n_steps(&self) -> u64 {
        (self.mission_time / self.time_step - 1e-9).ceil().max(1.0) as u64
    }

    /// Increments between two decisions.
    pub fn decision_steps(&self) -> u32 {
        match self.decision_every {
            DecisionEvery::Period => self.steps_per_decision,
            DecisionEvery::Increment => 1,
        }
    }

    /// Base station position: the centre of the area.
    pub fn bs(&self) -> (f64, f64) {
        (self.area_side / 2.0, self.area_side / 2.0)
    }
}

#[cfg(test)]
pub(crate) fn test_config() -> Config {
    Config {
        planner: "coverage".into(),
        drones: 6,
        area_side: 4000.0,
        mission_time: 2500.0,
        speed: 5.0,
        sensing_range: 500.0,
        comm_range: 1000.0,
        bs_range: 1000.0,
        decision_period: 2.0,
        time_step: 0.1,
        steps_per_decision: 20,
        speed_model: SpeedModel::Fixed,
        initial_heading: InitialHeading::Uniform,
        launch: Launch::Bs,
        boundary_rule: BoundaryRule::Resample,
        boundary_resets_timer: false,
        decision_every: DecisionEvery::Period,
        coverage_neighbor_range: NeighborRange::Comm,
        repulsion_gain: 1.0,
        predict_moves: PredictMoves::All,
        predict_boundary: PredictBoundary::Straight,
        next_hop_tie: NextHopTie::Nearest,
        last_contact_point: LastContactPoint::LinkBreak,
        info: Info::Sensed,
        target_start: TargetStart::Zero,
        target_start_time: 0.0,
        detection: Detection::Exact,
        immediate_check: ImmediateCheck::Instant,
        hybrid_weight: 0.5,
        random_turn_probability: 0.0,
    }
}
