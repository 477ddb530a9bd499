//! The engine's view of a scenario. Python validates the user's scenario first; the engine
//! checks again what it relies on, so that a bad request is an error, never a panic. What
//! depends on the planner is checked where both meet ([`crate::mission::check_request`]).

use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum SpeedModel {
    Fixed,
    Uniform,
    UniformPerDecision,
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum InitialHeading {
    Uniform,
    Spread,
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Launch {
    Bs,
    Uniform,
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum BoundaryRule {
    Resample,
    Reflect,
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum DecisionEvery {
    Period,
    Increment,
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum NeighborRange {
    Comm,
    Sensing,
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum PredictMoves {
    All,
    Neighbors,
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum PredictBoundary {
    Straight,
    Clip,
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum NextHopTie {
    Nearest,
    LowestIndex,
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum LastContactPoint {
    LinkBreak,
    NeighborPosition,
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Info {
    Sensed,
    Component,
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum TargetStart {
    Zero,
    Fixed,
    Uniform,
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Detection {
    Exact,
    IncrementEnd,
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum ImmediateCheck {
    Instant,
    IncrementEnd,
}

#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum DetectionModel {
    /// Certain detection inside the sensing disc (the paper).
    #[default]
    Disc,
    /// One look per drone per increment inside the disc, succeeding with p(d).
    Probabilistic,
}

#[derive(Clone, Copy, Debug, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Radio {
    /// A link within the range (the paper).
    #[default]
    Disc,
    /// Log-distance path loss with log-normal shadowing and a received-power threshold.
    LogDistance,
    /// Link with probability 1 / (1 + exp((d - range) / width)).
    Probabilistic,
}

/// Every parameter of a mission, as the engine uses it (ranges already on the ground), grouped
/// by concern. Field meanings and units are documented on the Python `Scenario`, whose flat
/// fields have the same names. A field left out takes its value from the group's `Default`:
/// the paper's scenario, the one source of the defaults, which the Python `Scenario` reads too.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    /// The path planner every drone runs (a name of [`crate::planners::PlannerKind`]).
    pub planner: String,
    pub world: World,
    pub team: Team,
    pub timing: Timing,
    pub motion: Motion,
    pub sensing: Sensing,
    pub links: LinkConfig,
    pub notify: Notify,
    pub target: TargetConfig,
    pub planners: PlannerParams,
}

/// The search area and the mission's length.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct World {
    /// Side L of the square area (m); the BS is at its centre.
    pub area_side: f64,
    /// Mission time T (s).
    pub mission_time: f64,
}

/// The drones: how many, how fast, how they launch, when they join and leave.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct Team {
    pub drones: usize,
    /// Speed V (m/s); the maximum under the `uniform*` speed models.
    pub speed: f64,
    pub speed_model: SpeedModel,
    pub initial_heading: InitialHeading,
    pub launch: Launch,
    /// Per-drone speed (m/s; the maximum under the `uniform*` speed models), or none.
    pub drone_speeds: Option<Vec<f64>>,
    /// Per-drone join time (s from the mission's start), or none (all at 0).
    pub drone_join_times: Option<Vec<f64>>,
    /// Flight time after which a drone leaves the mission (s), or none.
    pub battery_time: Option<f64>,
}

/// Decision periods and time increments.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct Timing {
    /// Decision period t_s (s).
    pub decision_period: f64,
    /// Time increment t_i (s).
    pub time_step: f64,
    /// t_s / t_i.
    pub steps_per_decision: u32,
    pub decision_every: DecisionEvery,
}

/// How drones stay inside the area.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct Motion {
    pub boundary_rule: BoundaryRule,
    pub boundary_resets_timer: bool,
}

/// Detection of the target, and false alarms.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct Sensing {
    /// Sensing radius r on the ground (m).
    pub sensing_range: f64,
    /// Per-drone sensing range on the ground (m), or none.
    pub drone_sensing_ranges: Option<Vec<f64>>,
    pub detection: Detection,
    pub detection_model: DetectionModel,
    /// Probabilistic detection: look success probability at distance 0.
    pub detection_p0: f64,
    /// Probabilistic detection: k in p(d) = p0 exp(-k (d / r)^2).
    pub detection_falloff: f64,
    /// False alarms per drone per second of target presence (1/s).
    pub false_alarm_rate: f64,
}

/// The radio: ranges and the link model.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct LinkConfig {
    /// Drone-drone range r_c (m).
    pub comm_range: f64,
    /// Drone-BS range on the ground (m).
    pub bs_range: f64,
    /// Per-drone communication range (m); a pair links within the smaller of its two ranges.
    pub drone_comm_ranges: Option<Vec<f64>>,
    pub radio: Radio,
    /// Log-distance radio: transmit power (dBm).
    pub tx_power_dbm: f64,
    /// Log-distance radio: path loss at the reference distance (dB).
    pub path_loss_ref_db: f64,
    /// Log-distance radio: reference distance d0 (m).
    pub path_loss_ref_distance: f64,
    /// Log-distance radio: path-loss exponent n.
    pub path_loss_exponent: f64,
    /// Log-distance radio: shadowing standard deviation (dB), drawn per link per increment.
    pub shadowing_sigma_db: f64,
    /// Log-distance radio: received-power threshold (dBm).
    pub rx_threshold_dbm: f64,
    /// Probabilistic radio: width of the fall of the link probability (m).
    pub link_width: f64,
}

/// Who knows of the target, and when the BS is checked.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct Notify {
    pub info: Info,
    pub immediate_check: ImmediateCheck,
}

/// The target: when it appears, how many, how it moves.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct TargetConfig {
    pub target_start: TargetStart,
    pub target_start_time: f64,
    /// Targets per run (one record per run and target).
    pub targets: u32,
    /// Target speed (m/s), straight line with a uniform heading, reflecting at the border.
    pub target_speed: f64,
}

/// The planners' parameters and readings.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlannerParams {
    pub coverage_neighbor_range: NeighborRange,
    pub repulsion_gain: f64,
    pub predict_moves: PredictMoves,
    pub predict_boundary: PredictBoundary,
    pub next_hop_tie: NextHopTie,
    pub last_contact_point: LastContactPoint,
    /// `hybrid` planner: weight of the coverage heading in [0, 1] (1: coverage, 0: connectivity).
    pub hybrid_weight: f64,
    /// `random_direction` planner: probability of a new uniform heading at each decision.
    pub random_turn_probability: f64,
}

/// Largest probabilistic-radio distance, in `link_width`s beyond the range: p < 2.1e-9 there.
pub const LINK_TAIL_WIDTHS: f64 = 20.0;

impl Config {
    /// Parse the JSON the Python layer sends, and check it.
    pub fn from_json(text: &str) -> Result<Self, String> {
        let cfg: Config = serde_json::from_str(text).map_err(|e| format!("engine configuration: {e}"))?;
        cfg.validate()?;
        Ok(cfg)
    }

    pub fn validate(&self) -> Result<(), String> {
        let pos = [
            ("area_side", self.world.area_side),
            ("mission_time", self.world.mission_time),
            ("speed", self.team.speed),
            ("sensing_range", self.sensing.sensing_range),
            ("comm_range", self.links.comm_range),
            ("bs_range", self.links.bs_range),
            ("decision_period", self.timing.decision_period),
            ("time_step", self.timing.time_step),
        ];
        for (name, v) in pos {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{name}: `{v}` must be a finite number > 0"));
            }
        }
        if !(self.planners.repulsion_gain.is_finite() && self.planners.repulsion_gain >= 0.0) {
            return Err(format!(
                "repulsion_gain: `{}` must be finite and >= 0",
                self.planners.repulsion_gain
            ));
        }
        if !(self.target.target_start_time.is_finite() && self.target.target_start_time >= 0.0) {
            return Err(format!(
                "target_start_time: `{}` must be finite and >= 0",
                self.target.target_start_time
            ));
        }
        if !(self.planners.hybrid_weight.is_finite() && (0.0..=1.0).contains(&self.planners.hybrid_weight)) {
            return Err(format!(
                "hybrid_weight: `{}` must be a number in [0, 1]",
                self.planners.hybrid_weight
            ));
        }
        if !(self.planners.random_turn_probability.is_finite()
            && (0.0..=1.0).contains(&self.planners.random_turn_probability))
        {
            return Err(format!(
                "random_turn_probability: `{}` must be a probability in [0, 1]",
                self.planners.random_turn_probability
            ));
        }
        if self.team.drones == 0 {
            return Err("drones: `0` must be at least 1".into());
        }
        if self.timing.steps_per_decision == 0 {
            return Err("steps_per_decision: must be at least 1".into());
        }
        let k = self.timing.decision_period / self.timing.time_step;
        if (k - self.timing.steps_per_decision as f64).abs() > 1e-6 * k.max(1.0) {
            return Err(format!(
                "decision_period: `{}` s is not {} x time_step `{}` s",
                self.timing.decision_period, self.timing.steps_per_decision, self.timing.time_step
            ));
        }
        if self.team.speed * self.timing.time_step >= self.world.area_side {
            return Err("speed: one step is longer than the area side".into());
        }
        self.validate_realism()?;
        Ok(())
    }

    fn validate_realism(&self) -> Result<(), String> {
        let n = self.team.drones;
        let lists = [
            ("drone_speeds", &self.team.drone_speeds, true),
            ("drone_sensing_ranges", &self.sensing.drone_sensing_ranges, false),
            ("drone_comm_ranges", &self.links.drone_comm_ranges, false),
            ("drone_join_times", &self.team.drone_join_times, true),
        ];
        for (name, list, zero_ok) in lists {
            if let Some(v) = list {
                if v.len() != n {
                    return Err(format!("{name}: {} values for {n} drones", v.len()));
                }
                if let Some(x) = v
                    .iter()
                    .find(|x| !(x.is_finite() && (**x > 0.0 || (zero_ok && **x >= 0.0))))
                {
                    return Err(format!(
                        "{name}: `{x}` must be a finite number {}",
                        if zero_ok { ">= 0" } else { "> 0" }
                    ));
                }
            }
        }
        if self.max_speed() * self.timing.time_step >= self.world.area_side {
            return Err("drone_speeds: one step is longer than the area side".into());
        }
        let prob = [("detection_p0", self.sensing.detection_p0)];
        for (name, v) in prob {
            if !(v.is_finite() && v > 0.0 && v <= 1.0) {
                return Err(format!("{name}: `{v}` must be a probability in (0, 1]"));
            }
        }
        let nonneg = [
            ("detection_falloff", self.sensing.detection_falloff),
            ("false_alarm_rate", self.sensing.false_alarm_rate),
            ("shadowing_sigma_db", self.links.shadowing_sigma_db),
            ("target_speed", self.target.target_speed),
        ];
        for (name, v) in nonneg {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("{name}: `{v}` must be a finite number >= 0"));
            }
        }
        for (name, v) in [
            ("tx_power_dbm", self.links.tx_power_dbm),
            ("path_loss_ref_db", self.links.path_loss_ref_db),
            ("rx_threshold_dbm", self.links.rx_threshold_dbm),
        ] {
            if !v.is_finite() {
                return Err(format!("{name}: `{v}` must be a finite number"));
            }
        }
        for (name, v) in [
            ("path_loss_ref_distance", self.links.path_loss_ref_distance),
            ("path_loss_exponent", self.links.path_loss_exponent),
            ("link_width", self.links.link_width),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{name}: `{v}` must be a finite number > 0"));
            }
        }
        if self.links.radio == Radio::LogDistance {
            if self.links.drone_comm_ranges.is_some() {
                return Err("drone_comm_ranges: the log_distance radio derives the range from the link budget; use radio = `disc` or `probabilistic`".into());
            }
            let r = self.log_distance_range();
            if !(r.is_finite() && r > 0.0) || r > 1e3 * self.world.area_side {
                return Err(format!("radio: the log_distance link budget gives a median range of `{r}` m; adjust tx_power_dbm, rx_threshold_dbm or the path loss"));
            }
        }
        if let Some(b) = self.team.battery_time {
            if !(b.is_finite() && b > 0.0) {
                return Err(format!("battery_time: `{b}` must be a finite number > 0"));
            }
        }
        if self.target.targets == 0 {
            return Err("targets: `0` must be at least 1".into());
        }
        Ok(())
    }

    /// The largest speed of any drone (m/s): the bound of every "cannot reach" argument.
    pub fn max_speed(&self) -> f64 {
        match &self.team.drone_speeds {
            Some(v) => v.iter().copied().fold(self.team.speed, f64::max),
            None => self.team.speed,
        }
    }

    /// The largest drone-drone range of the disc graph (m).
    pub fn max_comm_range(&self) -> f64 {
        match &self.links.drone_comm_ranges {
            Some(v) => v.iter().copied().fold(0.0, f64::max),
            None => self.links.comm_range,
        }
    }

    /// Log-distance radio: the distance at which the median received power equals the
    /// threshold, `d0 10^((P_t - PL0 - P_th) / (10 n))` (m). With no shadowing the radio is the
    /// disc of this radius.
    pub fn log_distance_range(&self) -> f64 {
        let margin = self.links.tx_power_dbm - self.links.path_loss_ref_db - self.links.rx_threshold_dbm;
        self.links.path_loss_ref_distance * 10f64.powf(margin / (10.0 * self.links.path_loss_exponent))
    }

    /// Whether every realism option is off (a mission then takes the paper's fast path).
    pub fn is_paper_model(&self) -> bool {
        self.team.drone_speeds.is_none()
            && self.sensing.drone_sensing_ranges.is_none()
            && self.links.drone_comm_ranges.is_none()
            && self.sensing.detection_model == DetectionModel::Disc
            && self.sensing.false_alarm_rate == 0.0
            && self.links.radio == Radio::Disc
            && self.team.drone_join_times.is_none()
            && self.team.battery_time.is_none()
            && self.target.target_speed == 0.0
    }

    /// Number of increments in the mission; the last one is cut at `mission_time`.
    pub fn n_steps(&self) -> u64 {
        (self.world.mission_time / self.timing.time_step - 1e-9).ceil().max(1.0) as u64
    }

    /// Increments between two decisions.
    pub fn decision_steps(&self) -> u32 {
        match self.timing.decision_every {
            DecisionEvery::Period => self.timing.steps_per_decision,
            DecisionEvery::Increment => 1,
        }
    }

    /// Base station position: the centre of the area.
    pub fn bs(&self) -> (f64, f64) {
        (self.world.area_side / 2.0, self.world.area_side / 2.0)
    }
}

#[cfg(test)]
pub(crate) fn test_config() -> Config {
    Config::paper("coverage", 6)
}

impl Config {
    /// The paper's scenario (Section IV, r_c = 1000 m) for a planner and a team size, with every
    /// reading at its default: the same as the Python `Scenario(planner=..., drones=...)`.
    pub fn paper(planner: &str, drones: usize) -> Config {
        let mut cfg = Config {
            planner: planner.into(),
            ..Config::default()
        };
        cfg.team.drones = drones;
        cfg
    }
}

impl Default for Config {
    /// The paper's default scenario (Section IV): the coverage planner, 26 drones, r_c = 1000 m,
    /// every reading at its default and every realism option off.
    fn default() -> Self {
        Config {
            planner: "coverage".into(),
            world: World::default(),
            team: Team::default(),
            timing: Timing::default(),
            motion: Motion::default(),
            sensing: Sensing::default(),
            links: LinkConfig::default(),
            notify: Notify::default(),
            target: TargetConfig::default(),
            planners: PlannerParams::default(),
        }
    }
}

impl Default for World {
    fn default() -> Self {
        World {
            area_side: 4000.0,
            mission_time: 2500.0,
        }
    }
}

impl Default for Team {
    fn default() -> Self {
        Team {
            drones: 26,
            speed: 5.0,
            speed_model: SpeedModel::Fixed,
            initial_heading: InitialHeading::Uniform,
            launch: Launch::Bs,
            drone_speeds: None,
            drone_join_times: None,
            battery_time: None,
        }
    }
}

impl Default for Timing {
    fn default() -> Self {
        Timing {
            decision_period: 2.0,
            time_step: 0.1,
            steps_per_decision: 20,
            decision_every: DecisionEvery::Period,
        }
    }
}

impl Default for Motion {
    fn default() -> Self {
        Motion {
            boundary_rule: BoundaryRule::Resample,
            boundary_resets_timer: false,
        }
    }
}

impl Default for Sensing {
    fn default() -> Self {
        Sensing {
            sensing_range: 500.0,
            drone_sensing_ranges: None,
            detection: Detection::Exact,
            detection_model: DetectionModel::Disc,
            detection_p0: 1.0,
            detection_falloff: 0.0,
            false_alarm_rate: 0.0,
        }
    }
}

impl Default for LinkConfig {
    fn default() -> Self {
        LinkConfig {
            comm_range: 1000.0,
            bs_range: 1000.0,
            drone_comm_ranges: None,
            radio: Radio::Disc,
            tx_power_dbm: 20.0,
            path_loss_ref_db: 40.0,
            path_loss_ref_distance: 1.0,
            path_loss_exponent: 3.0,
            shadowing_sigma_db: 0.0,
            rx_threshold_dbm: -110.0,
            link_width: 50.0,
        }
    }
}

impl Default for Notify {
    fn default() -> Self {
        Notify {
            info: Info::Sensed,
            immediate_check: ImmediateCheck::Instant,
        }
    }
}

impl Default for TargetConfig {
    fn default() -> Self {
        TargetConfig {
            target_start: TargetStart::Zero,
            target_start_time: 0.0,
            targets: 1,
            target_speed: 0.0,
        }
    }
}

impl Default for PlannerParams {
    fn default() -> Self {
        PlannerParams {
            coverage_neighbor_range: NeighborRange::Comm,
            repulsion_gain: 1.0,
            predict_moves: PredictMoves::All,
            predict_boundary: PredictBoundary::Straight,
            next_hop_tie: NextHopTie::Nearest,
            last_contact_point: LastContactPoint::LinkBreak,
            hybrid_weight: 0.5,
            random_turn_probability: 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_field_takes_the_default_and_the_defaults_round_trip() {
        let text = serde_json::to_string(&Config::default()).unwrap();
        let back = Config::from_json(&text).unwrap();
        assert_eq!(serde_json::to_string(&back).unwrap(), text);
        let cfg = Config::from_json("{\"team\": {\"drones\": 4}}").unwrap();
        assert_eq!(cfg.team.drones, 4);
        assert_eq!(cfg.team.speed, Config::default().team.speed);
        assert_eq!(cfg.links.comm_range, Config::default().links.comm_range);
        for bad in ["{\"drones\": 4}", "{\"team\": {\"drone\": 4}}"] {
            assert!(Config::from_json(bad).unwrap_err().contains("unknown field"), "{bad}");
        }
    }
}
