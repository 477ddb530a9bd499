//! The scenario: every field declared once, and every check of a scenario.
//!
//! Each field is one line of [`scenario_fields!`](crate::scenario_fields) below: its group,
//! Rust type, default (the paper's scenario, Section IV), unit, bounds, whether the paper
//! states it, and what it means. The groups' structs and `Default`s, the table [`FIELDS`]
//! (exported to Python, the command line and the docs), and the per-field checks come from it.
//! The checks that involve several fields follow in [`Config::validate`]; what depends on the
//! planner is checked where both meet ([`crate::mission::check_request`]).

use crate::math;
use crate::schema::{Bounds, ConfigError, FieldSpec, Kind, Source};

crate::options! {
    /// How fast each drone flies.
    SpeedModel {
        /// Every drone flies at `speed`.
        Fixed = "fixed",
        /// Each drone draws its speed once from U[0, speed].
        Uniform = "uniform",
        /// Redrawn at every decision.
        UniformPerDecision = "uniform_per_decision",
    }

    /// The launch headings.
    InitialHeading {
        /// I.i.d. uniform in [0, 2 pi).
        Uniform = "uniform",
        /// Evenly 2 pi / N apart with one random offset.
        Spread = "spread",
    }

    /// Where the drones start.
    Launch {
        /// Above the base station (the paper).
        Bs = "bs",
        /// Uniformly at random over the area (a pre-deployed swarm).
        Uniform = "uniform",
    }

    /// What a drone whose next step would leave the area does.
    BoundaryRule {
        /// A uniform heading that stays inside.
        Resample = "resample",
        /// A specular reflection.
        Reflect = "reflect",
    }

    /// How often the planners decide.
    DecisionEvery {
        /// Every decision period t_s.
        Period = "period",
        /// Every increment t_i.
        Increment = "increment",
    }

    /// The coverage planner's neighbours.
    NeighborRange {
        /// Within comm_range.
        Comm = "comm",
        /// Within sensing_range.
        Sensing = "sensing",
    }

    /// Which drones the connectivity planner's predicted routing tables move.
    PredictMoves {
        /// Every drone.
        All = "all",
        /// The deciding drone and its current neighbours (Table I).
        Neighbors = "neighbors",
    }

    /// How predicted positions meet the area's border.
    PredictBoundary {
        /// Straight lines.
        Straight = "straight",
        /// Clipped to the area.
        Clip = "clip",
    }

    /// The next hop among the neighbours one hop closer to the BS.
    NextHopTie {
        /// The nearest one.
        Nearest = "nearest",
        /// The one with the lowest index.
        LowestIndex = "lowest_index",
    }

    /// Where the connectivity planner's pull points.
    LastContactPoint {
        /// Where the neighbour will be when the link breaks.
        LinkBreak = "link_break",
        /// The neighbour's current position.
        NeighborPosition = "neighbor_position",
    }

    /// Who knows of the target.
    Info {
        /// Only the drones that sensed it.
        Sensed = "sensed",
        /// Also every drone connected to one that knows.
        Component = "component",
    }

    /// When the target appears.
    TargetStart {
        /// At t = 0.
        Zero = "zero",
        /// At target_start_time.
        Fixed = "fixed",
        /// Uniformly in [0, T - t_d].
        Uniform = "uniform",
    }

    /// The detection instant.
    Detection {
        /// The first entry of the sensing disc within an increment.
        Exact = "exact",
        /// Rounded up to the increment's end.
        IncrementEnd = "increment_end",
    }

    /// When the immediate notification looks for a route.
    ImmediateCheck {
        /// At the detection instant (positions interpolated).
        Instant = "instant",
        /// At the end of the detection increment.
        IncrementEnd = "increment_end",
    }

    /// How a drone within range detects the target.
    DetectionModel {
        /// Certain detection inside the sensing disc (the paper).
        Disc = "disc",
        /// One look per drone per increment inside the disc, succeeding with p(d).
        Probabilistic = "probabilistic",
    }

    /// What each drone knows of the others and of the routes.
    NetworkModel {
        /// Exact and instant knowledge of every drone and route (the paper).
        Ideal = "ideal",
        /// Each drone's own view, learnt from hello and topology messages.
        Protocol = "protocol",
    }

    /// Which drones send topology messages, and what they list.
    TcSenders {
        /// Every drone, listing every neighbour it holds a hello of.
        All = "all",
        /// OLSR's multipoint relays only, listing the neighbours that chose them.
        Mpr = "mpr",
    }

    /// Which drones can talk, for notification.
    Radio {
        /// A link within the range (the paper).
        Disc = "disc",
        /// Log-distance path loss with log-normal shadowing and a received-power threshold.
        LogDistance = "log_distance",
        /// Link with probability 1 / (1 + exp((d - range) / width)).
        Probabilistic = "probabilistic",
    }
}

/// The planner field: its choices are the engine's planners ([`crate::planners::PlannerKind`]).
const PLANNER_FIELD: FieldSpec = FieldSpec {
    name: "planner",
    group: "",
    kind: Kind::Text,
    unit: "",
    bounds: Bounds::NONE,
    source: Source::Paper,
    doc: "Path planner run by every drone: `coverage` (paper Fig. 1), `connectivity` (paper Fig. 2), \
          `static` (drones placed uniformly at random, not moving), `hybrid` (a weighted blend of the first two, \
          see hybrid_weight), `detect_then_deliver` (coverage until the drone knows of the target, then toward \
          the BS), `random_direction` (no interaction), `lawnmower` (a boustrophedon sweep of one strip per \
          drone). Or a planner outside the engine: `python:package.module:Name` (a Python planner named by its \
          import path) or a name an installed package registers (entry point group `swarmscout.planners`, a \
          planner crate built outside swarmscout, say). See docs/planners.md.",
};

const POSITIVE: Bounds = Bounds::gt(0.0);
const NONNEG: Bounds = Bounds::ge(0.0);
const UNIT: Bounds = Bounds::closed(0.0, 1.0);

crate::scenario_fields! {
    /// The search area and the mission's length.
    world: World {
        area_side: f64 = 4000.0, "m", POSITIVE, Paper, "Side L of the square search area (m); the BS is at its centre.";
        mission_time: f64 = 2500.0, "s", POSITIVE, Paper, "Mission (travel) time T (s).";
    }

    /// The drones: how many, how fast, how they launch, when they join and leave.
    team: Team {
        drones: usize = 26, "count", Bounds::closed(1.0, 1_000_000.0), Paper, "Number of drones N_m.";
        speed: f64 = 5.0, "m/s", POSITIVE, Paper, "Drone speed V (m/s); with a `uniform*` speed model, the maximum V_m.";
        speed_model: SpeedModel = SpeedModel::Fixed, "", Bounds::NONE, Chosen,
            "`fixed`: every drone flies at `speed`; `uniform`: each drone draws its speed once from U[0, speed]; `uniform_per_decision`: redrawn at every decision.";
        initial_heading: InitialHeading = InitialHeading::Uniform, "", Bounds::NONE, Chosen,
            "Launch headings: `uniform` i.i.d. in [0, 2pi), or `spread` evenly 2pi/N apart with one random offset.";
        launch: Launch = Launch::Bs, "", Bounds::NONE, Chosen,
            "Where the drones start: above the base station (`bs`, the paper), or spread uniformly at random over the area (`uniform`, a pre-deployed swarm).";
        drone_speeds: Option<Vec<f64>> = None, "m/s", POSITIVE, Realism,
            "Heterogeneous team: the speed of each drone (one per drone); with a `uniform*` speed model, each drone's maximum. Unset: every drone uses `speed`.";
        drone_join_times: Option<Vec<f64>> = None, "s", NONNEG, Realism,
            "When each drone joins (from the mission's start, one per drone), rounded up to a decision instant; it launches from above the BS. Unset: all at 0.";
        battery_time: Option<f64> = None, "s", POSITIVE, Realism,
            "Flight time after which a drone leaves the mission (rounded up to a decision instant): it vanishes with what it knows. Unset: no limit.";
    }

    /// Decision periods and time increments.
    timing: Timing {
        decision_period: f64 = 2.0, "s", POSITIVE, Paper, "Decision (sensing) period t_s (s).";
        time_step: f64 = 0.1, "s", POSITIVE, Chosen, "Time increment t_i (s); decision_period must be a whole number of them.";
        decision_every: DecisionEvery = DecisionEvery::Period, "", Bounds::NONE, Chosen,
            "Planner decisions every `period` (t_s) or at every `increment` (t_i).";
    }

    /// How drones stay inside the area.
    motion: Motion {
        boundary_rule: BoundaryRule = BoundaryRule::Resample, "", Bounds::NONE, Chosen,
            "When the next step would leave the area: `resample` a uniform heading that stays inside (paper: 'a random direction toward A'), or `reflect` specularly.";
        boundary_resets_timer: bool = false, "", Bounds::NONE, Chosen, "Whether a boundary turn restarts the drone's decision timer.";
    }

    /// Detection of the target, and false alarms.
    sensing: Sensing {
        sensing_range: f64 = 500.0, "m", POSITIVE, Paper, "Sensing disc radius r (m), below the area's diagonal.";
        drone_sensing_ranges: Option<Vec<f64>> = None, "m", POSITIVE, Realism,
            "Heterogeneous team: the sensing range of each drone (one per drone). Unset: every drone uses `sensing_range`. The planners still use `sensing_range`.";
        detection: Detection = Detection::Exact, "", Bounds::NONE, Chosen,
            "Detection instant: `exact` first entry of the sensing disc within an increment, or rounded up to the `increment_end`.";
        detection_model: DetectionModel = DetectionModel::Disc, "", Bounds::NONE, Realism,
            "`disc`: a drone within its sensing range detects the target at once (the paper); `probabilistic`: one look per drone and increment while within range, succeeding with p(d) = detection_p0 * exp(-detection_falloff * (d / r)^2).";
        detection_p0: f64 = 1.0, "", Bounds::open_closed(0.0, 1.0), Realism, "Probabilistic detection: success probability of a look at distance 0.";
        detection_falloff: f64 = 0.0, "", NONNEG, Realism,
            "Probabilistic detection: k in p(d) = p0 exp(-k (d/r)^2) (dimensionless); p(r) = p0 e^-k at the edge of the range.";
        false_alarm_rate: f64 = 0.0, "1/s", NONNEG, Realism,
            "False alarms per drone per second while the target is present; a drone with a false alarm reports a false target over its routes (record column t_false_notify).";
    }

    /// The radio: ranges and the link model.
    links: LinkConfig {
        comm_range: f64 = 1000.0, "m", POSITIVE, Paper, "Drone-to-drone transmission range r_c (m).";
        bs_range: f64 = 1000.0, "m", POSITIVE, Chosen, "Drone-to-base-station link range r_bs (m); unset in a scenario means equal to comm_range.";
        drone_comm_ranges: Option<Vec<f64>> = None, "m", POSITIVE, Realism,
            "Heterogeneous team: the radio range of each drone (one per drone); two drones link within the smaller of their two ranges, the BS link uses `bs_range`. The planners still predict with `comm_range`.";
        radio: Radio = Radio::Disc, "", Bounds::NONE, Realism,
            "Links used for notification: `disc` within the ranges (the paper); `log_distance` path loss with shadowing and a power threshold; `probabilistic` with link probability 1 / (1 + exp((d - range) / link_width)). Planners always predict with the disc.";
        tx_power_dbm: f64 = 20.0, "dBm", Bounds::ANY, Realism, "Log-distance radio: transmit power P_t.";
        path_loss_ref_db: f64 = 40.0, "dB", Bounds::ANY, Realism, "Log-distance radio: path loss PL0 at the reference distance d0.";
        path_loss_ref_distance: f64 = 1.0, "m", POSITIVE, Realism, "Log-distance radio: reference distance d0.";
        path_loss_exponent: f64 = 3.0, "", POSITIVE, Realism, "Log-distance radio: path-loss exponent n (dimensionless).";
        shadowing_sigma_db: f64 = 0.0, "dB", NONNEG, Realism,
            "Log-distance radio: standard deviation of the log-normal shadowing, drawn per link and increment, clipped at 6 sigma; 0 makes the radio a disc.";
        rx_threshold_dbm: f64 = -110.0, "dBm", Bounds::ANY, Realism, "Log-distance radio: received-power threshold P_th of a link.";
        link_width: f64 = 50.0, "m", POSITIVE, Realism, "Probabilistic radio: width w of the fall of the link probability around the range.";
    }

    /// Who knows of the target, and when the BS is checked.
    notify: Notify {
        info: Info = Info::Sensed, "", Bounds::NONE, Chosen,
            "Who knows of the target: only drones that `sensed` it, or also every drone connected to one that knows (`component`, store-carry-forward).";
        immediate_check: ImmediateCheck = ImmediateCheck::Instant, "", Bounds::NONE, Chosen,
            "Immediate notification: a route at the detection `instant` (positions interpolated), or at the end of the detection increment.";
    }

    /// What each drone knows: the paper's oracle, or a routing protocol's messages.
    network: NetworkConfig {
        network: NetworkModel = NetworkModel::Ideal, "", Bounds::NONE, Realism,
            "`ideal`: every drone knows the exact position and heading of every drone in range and the exact shortest-hop routes, at once (the paper); `protocol`: each drone knows only what hello and topology messages told it (see docs/network.md), and notifies along its own routes.";
        hello_interval: f64 = 2.0, "s", Bounds::closed(0.01, 3600.0), Realism,
            "Protocol network: time between two hellos of a drone (OLSR's HELLO_INTERVAL); each hello is sent up to jitter x interval early, uniformly (OLSR's MAXJITTER).";
        jitter: f64 = 0.25, "", Bounds::closed(0.0, 0.5), Realism,
            "Protocol network: the largest advance of a hello or topology message, as a fraction of its interval (dimensionless; OLSR: 1/4).";
        neighbor_hold_time: f64 = 6.0, "s", POSITIVE, Realism,
            "Protocol network: a neighbour not heard for this long is dropped from the table (OLSR's NEIGHB_HOLD_TIME, three hellos).";
        tc_interval: f64 = 5.0, "s", Bounds::closed(0.01, 3600.0), Realism,
            "Protocol network: time between two topology messages of a drone, flooded over the links that exist (OLSR's TC_INTERVAL).";
        tc_hold_time: f64 = 15.0, "s", POSITIVE, Realism,
            "Protocol network: a drone's topology message is forgotten after this long (OLSR's TOP_HOLD_TIME, three intervals).";
        tc_senders: TcSenders = TcSenders::All, "", Bounds::NONE, Realism,
            "Protocol network: who sends topology messages. `all`: every drone, listing every drone it holds a hello of; `mpr`: as OLSR, only a drone that a neighbour chose as its multipoint relay (from the neighbours' neighbours that hellos list), listing the neighbours that chose it; a link then counts for routes once both ends hear each other, and two-hop routes come from the neighbours' hellos.";
        per_hop_delay: f64 = 0.005, "s", Bounds::closed(0.0, 10.0), Realism,
            "Protocol network: time a message takes over one link (topology floods and notifications).";
        message_loss: f64 = 0.0, "", UNIT, Realism,
            "Protocol network: probability that one reception of a message (hello, topology or notification, per link) is lost (dimensionless).";
        notify_retry_interval: f64 = 1.0, "s", Bounds::closed(0.01, 3600.0), Realism,
            "Protocol network: a drone that knows of the target sends the notification along its own routes again after this long, until the BS has it.";
        dead_reckoning: bool = false, "", Bounds::NONE, Realism,
            "Protocol network: whether a drone moves what it heard of another forward along the heard heading and speed to the decision instant (otherwise it uses the heard position).";
    }

    /// The target: when it appears, how many, how it moves.
    target: TargetConfig {
        target_start: TargetStart = TargetStart::Zero, "", Bounds::NONE, Chosen,
            "When the target appears: at t = 0 (`zero`), at `target_start_time` (`fixed`), or uniformly in [0, T - t_d] (`uniform`). Times are measured from it.";
        target_start_time: f64 = 0.0, "s", NONNEG, Chosen, "Appearance time of the target with target_start = `fixed`, before mission_time.";
        targets: u32 = 1, "count", Bounds::closed(1.0, 10_000.0), Realism,
            "Targets per run: each is an independent uniform target met by the same swarm; one record per (run, target), column `target`.";
        target_speed: f64 = 0.0, "m/s", NONNEG, Realism,
            "Target speed: a straight line with a uniform heading, reflected at the area's border; 0 is a stationary target.";
    }

    /// The planners' parameters and readings.
    planners: PlannerParams {
        coverage_neighbor_range: NeighborRange = NeighborRange::Comm, "", Bounds::NONE, Chosen,
            "Coverage planner: neighbours are the drones within comm_range (`comm`) or within sensing_range (`sensing`).";
        repulsion_gain: f64 = 1.0, "1/m", NONNEG, Chosen, "Coverage planner: constant of the 1/d repulsion between drones.";
        predict_moves: PredictMoves = PredictMoves::All, "", Bounds::NONE, Chosen,
            "Connectivity planner: the routing tables R+ and R_next move `all` drones forward, or only the deciding drone and its current `neighbors` (Table I).";
        predict_boundary: PredictBoundary = PredictBoundary::Straight, "", Bounds::NONE, Chosen,
            "Connectivity planner: predicted positions run on `straight` lines, or are `clip`ped to the area.";
        next_hop_tie: NextHopTie = NextHopTie::Nearest, "", Bounds::NONE, Chosen,
            "Routing: among neighbours one hop closer to the BS, the next hop is the `nearest` one or the one with the `lowest_index`.";
        last_contact_point: LastContactPoint = LastContactPoint::LinkBreak, "", Bounds::NONE, Chosen,
            "Connectivity planner: the pull points to where neighbour j will be when the link breaks (`link_break`), or to j's current position (`neighbor_position`).";
        hybrid_weight: f64 = 0.5, "", UNIT, Planner,
            "`hybrid` planner: weight w in [0, 1] of the coverage heading against the connectivity heading (dimensionless); 1 is exactly `coverage`, 0 exactly `connectivity`.";
        random_turn_probability: f64 = 0.0, "", UNIT, Planner,
            "`random_direction` planner: probability (per drone and decision) of turning to a new uniform heading; 0 flies straight, turned only by the boundary rule.";
    }
}

/// Largest probabilistic-radio distance, in `link_width`s beyond the range: p < 2.1e-9 there.
pub const LINK_TAIL_WIDTHS: f64 = 20.0;

/// A range may be at most this many times the area's diagonal (any range above the diagonal
/// already links every pair).
pub const MAX_RANGE_DIAGONALS: f64 = 1000.0;

/// At most this many increments fit between two decisions.
pub const MAX_STEPS_PER_DECISION: f64 = 2_147_483_648.0;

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
            network: NetworkConfig::default(),
            target: TargetConfig::default(),
            planners: PlannerParams::default(),
        }
    }
}

/// The declaration of field `name`.
pub fn field(name: &str) -> Option<&'static FieldSpec> {
    FIELDS.iter().find(|f| f.name == name)
}

impl Config {
    /// Parse the JSON of a configuration (its groups of fields), and check it.
    pub fn from_json(text: &str) -> Result<Self, ConfigError> {
        let mut de = serde_json::Deserializer::from_str(text);
        let cfg: Config = serde_path_to_error::deserialize(&mut de)
            .map_err(|e| parse_error(&e.path().to_string(), &e.inner().to_string()))?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// Every check of the scenario: each field against its declaration, then the checks that
    /// involve several fields.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let n = self.team.drones;
        for (spec, value) in self.field_values() {
            value.check(spec, n)?;
        }
        self.check_timing()?;
        self.check_ranges()?;
        self.check_radio()?;
        self.check_network()?;
        Ok(())
    }

    /// The protocol network's fields are set only with `network = "protocol"`, which models
    /// neither false alarms nor several targets.
    fn check_network(&self) -> Result<(), ConfigError> {
        let net = &self.network;
        if net.network == NetworkModel::Ideal {
            let default = serde_json::to_value(NetworkConfig::default()).unwrap_or_default();
            let given = serde_json::to_value(net).unwrap_or_default();
            if let Some((name, value)) = given
                .as_object()
                .into_iter()
                .flatten()
                .find(|(k, v)| default.get(k.as_str()) != Some(v))
            {
                // a choice as written in a scenario (`mpr`, not `"mpr"`)
                let value = value.as_str().map_or_else(|| value.to_string(), str::to_owned);
                return Err(ConfigError::custom(
                    &[name.as_str(), "network"],
                    &value,
                    format!("{name}: `{value}` is used only by the protocol network; set network = `protocol` as well, or leave {name} unset"),
                    "unset with network = `ideal`",
                ));
            }
            return Ok(());
        }
        if self.sensing.false_alarm_rate > 0.0 {
            return Err(ConfigError::custom(
                &["false_alarm_rate", "network"],
                self.sensing.false_alarm_rate,
                "false_alarm_rate: the protocol network does not carry false alarms; use false_alarm_rate = 0 with network = `protocol`",
                "0 with network = `protocol`",
            ));
        }
        if self.target.targets > 1 {
            return Err(ConfigError::custom(
                &["targets", "network"],
                self.target.targets,
                "targets: with network = `protocol` the notification messages of one target change the views of the next; use targets = 1",
                "targets = 1 with network = `protocol`",
            ));
        }
        Ok(())
    }

    fn check_timing(&self) -> Result<(), ConfigError> {
        let (ts, ti, t) = (
            self.timing.decision_period,
            self.timing.time_step,
            self.world.mission_time,
        );
        let ratio = ts / ti;
        if ratio > MAX_STEPS_PER_DECISION {
            return Err(ConfigError::custom(
                &["decision_period", "time_step"],
                ts,
                format!("decision_period: `{ts}` s is {ratio:.3e} time steps of `{ti}` s; at most 2^31 increments fit between two decisions"),
                "decision_period / time_step at most 2^31",
            ));
        }
        if (ratio - ratio.round()).abs() > 1e-9 * ratio.max(1.0) || ratio.round() < 1.0 {
            return Err(ConfigError::custom(
                &["decision_period", "time_step"],
                ts,
                format!("decision_period: `{ts}` s is not a whole number of time_step `{ti}` s (ratio {ratio:.6}); choose t_s = k * t_i with k >= 1"),
                "a whole multiple of time_step",
            ));
        }
        if ti > t {
            return Err(ConfigError::custom(
                &["time_step", "mission_time"],
                ti,
                format!("time_step: `{ti}` s is longer than mission_time `{t}` s"),
                "time_step <= mission_time",
            ));
        }
        if self.target.target_start == TargetStart::Fixed && self.target.target_start_time >= t {
            let t0 = self.target.target_start_time;
            return Err(ConfigError::custom(
                &["target_start_time", "mission_time"],
                t0,
                format!("target_start_time: `{t0}` s is not before mission_time `{t}` s"),
                "target_start_time < mission_time",
            ));
        }
        Ok(())
    }

    fn check_ranges(&self) -> Result<(), ConfigError> {
        let (l, ti) = (self.world.area_side, self.timing.time_step);
        let diagonal = l * std::f64::consts::SQRT_2;
        let v = self.max_speed();
        if v * ti >= l {
            let name = if v > self.team.speed { "drone_speeds" } else { "speed" };
            return Err(ConfigError::custom(
                &[name, "time_step", "area_side"],
                v,
                format!("{name}: one step of `{v}` m/s x time_step `{ti}` s is longer than area_side `{l}` m; the boundary rule cannot keep a drone inside"),
                "speed x time_step < area_side",
            ));
        }
        let vt = self.target.target_speed;
        if vt * ti >= l {
            return Err(ConfigError::custom(
                &["target_speed", "time_step", "area_side"],
                vt,
                format!("target_speed: one step of `{vt:?}` m/s x time_step `{ti}` s is longer than area_side `{l}` m; the target would leave the area within one increment"),
                "target_speed x time_step < area_side",
            ));
        }
        let mut sensing = vec![("sensing_range", self.sensing.sensing_range)];
        sensing.extend(
            self.sensing
                .drone_sensing_ranges
                .iter()
                .flatten()
                .map(|&r| ("drone_sensing_ranges", r)),
        );
        if let Some((name, r)) = sensing.into_iter().find(|(_, r)| *r >= diagonal) {
            return Err(ConfigError::custom(
                &[name, "area_side"],
                r,
                format!("{name}: `{r}` m covers the whole area (area_side `{l}` m, diagonal {diagonal:.4} m) from anywhere; use a sensing range below the diagonal, or a larger area_side"),
                "below the area's diagonal",
            ));
        }
        let mut radio = vec![("comm_range", self.links.comm_range), ("bs_range", self.links.bs_range)];
        radio.extend(
            self.links
                .drone_comm_ranges
                .iter()
                .flatten()
                .map(|&r| ("drone_comm_ranges", r)),
        );
        if let Some((name, r)) = radio.into_iter().find(|(_, r)| *r > MAX_RANGE_DIAGONALS * diagonal) {
            return Err(ConfigError::custom(
                &[name, "area_side"],
                r,
                format!("{name}: `{r}` m is more than 1000 times the area's diagonal (area_side `{l}` m, diagonal {diagonal:.4} m); any range above the diagonal already links every pair"),
                "at most 1000 x the area's diagonal",
            ));
        }
        Ok(())
    }

    fn check_radio(&self) -> Result<(), ConfigError> {
        if self.links.radio != Radio::LogDistance {
            return Ok(());
        }
        if self.links.drone_comm_ranges.is_some() {
            return Err(ConfigError::custom(
                &["drone_comm_ranges", "radio"],
                "a list",
                "drone_comm_ranges: the log_distance radio derives the range from the link budget; use radio = `disc` or `probabilistic` with per-drone ranges",
                "unset with radio = `log_distance`",
            ));
        }
        let r = self.log_distance_range();
        if !(r.is_finite() && r > 0.0) || r > 1e3 * self.world.area_side {
            return Err(ConfigError::custom(
                &["radio", "tx_power_dbm", "rx_threshold_dbm"],
                format!("{r:.3e}"),
                format!("radio: the log_distance link budget gives a median range of `{r:.3e}` m; adjust tx_power_dbm, rx_threshold_dbm or the path loss"),
                "a median range in (0, 1000 x area_side]",
            ));
        }
        Ok(())
    }

    /// Increments in a decision period: t_s / t_i, a whole number (checked by `validate`).
    pub fn steps_per_decision(&self) -> u32 {
        (self.timing.decision_period / self.timing.time_step).round() as u32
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
        self.links.path_loss_ref_distance * math::powf(10f64, margin / (10.0 * self.links.path_loss_exponent))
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
            DecisionEvery::Period => self.steps_per_decision(),
            DecisionEvery::Increment => 1,
        }
    }

    /// Base station position: the centre of the area.
    pub fn bs(&self) -> (f64, f64) {
        (self.world.area_side / 2.0, self.world.area_side / 2.0)
    }
}

/// A configuration that does not parse (`what`, the parser's message, at `path`, such as
/// `team.drones`): the error names the field, with what it allows.
pub fn parse_error(path: &str, what: &str) -> ConfigError {
    let name = path.rsplit('.').next().unwrap_or(path);
    match field(name) {
        Some(spec) if name != "." && !what.starts_with("unknown field") => ConfigError::custom(
            &[name],
            "",
            format!("{name}: {what}; must be {}", spec.allowed()),
            spec.allowed(),
        ),
        _ => ConfigError::custom(&[name], "", format!("{path}: {what}"), "a scenario field").with_hint(format!(
            "the fields are {}",
            FIELDS.iter().map(|f| f.name).collect::<Vec<_>>().join(", ")
        )),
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mission::{check_request, check_scenario};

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
            assert!(
                Config::from_json(bad).unwrap_err().message.contains("unknown field"),
                "{bad}"
            );
        }
    }

    #[test]
    fn a_target_that_would_leave_the_area_in_one_step_is_refused() {
        let mut cfg = Config::default();
        cfg.target.target_speed = 1e308; // its position would overflow to NaN
        let err = cfg.validate().unwrap_err();
        assert_eq!(err.fields, ["target_speed", "time_step", "area_side"], "{err}");
        cfg.target.target_speed = 0.999 * cfg.world.area_side / cfg.timing.time_step;
        assert!(cfg.validate().is_ok());
    }

    #[test]
    fn a_mistyped_field_is_named_with_what_it_allows() {
        let err = Config::from_json("{\"team\": {\"drones\": \"many\"}}").unwrap_err();
        assert_eq!(err.fields, ["drones"]);
        assert!(
            err.message.starts_with("drones: ") && err.message.contains("from 1 to 1000000"),
            "{err}"
        );
        let err = Config::from_json("{\"links\": {\"radio\": \"laser\"}}").unwrap_err();
        assert_eq!(err.fields, ["radio"]);
        assert!(err.message.contains("`disc`, `log_distance`, `probabilistic`"), "{err}");
    }

    #[test]
    fn every_field_is_declared_once_with_its_group_and_default() {
        let names: Vec<_> = FIELDS.iter().map(|f| f.name).collect();
        let mut unique = names.clone();
        unique.sort_unstable();
        unique.dedup();
        assert_eq!(unique.len(), names.len(), "a field declared twice");
        // the serialised configuration has exactly the declared fields, in their groups
        let json = serde_json::to_value(Config::default()).unwrap();
        let mut serialised = vec!["planner".to_string()];
        for (group, fields) in json.as_object().unwrap() {
            if let Some(fields) = fields.as_object() {
                for name in fields.keys() {
                    assert_eq!(field(name).map(|f| f.group), Some(group.as_str()), "{name}");
                    serialised.push(name.clone());
                }
            }
        }
        assert_eq!(serialised.len(), FIELDS.len());
        // each default as the schema shows it is the serialised default
        for (spec, value) in Config::default().field_values() {
            assert_eq!(json[spec.group][spec.name], value.json(), "{}", spec.name);
        }
    }

    #[test]
    fn each_bound_is_checked_at_its_edge() {
        for spec in FIELDS.iter().filter(|f| matches!(f.kind, Kind::Number | Kind::Integer)) {
            let b = spec.bounds;
            for (edge, inclusive) in [(b.min, b.min_inclusive), (b.max, b.max_inclusive)] {
                if !edge.is_finite() {
                    continue;
                }
                let mut json = serde_json::to_value(Config::default()).unwrap();
                json[spec.group][spec.name] = if spec.kind == Kind::Integer {
                    serde_json::Value::from(edge as u64)
                } else {
                    serde_json::Value::from(edge)
                };
                let res = serde_json::from_value::<Config>(json)
                    .unwrap()
                    .field_values()
                    .into_iter()
                    .find(|(s, _)| s.name == spec.name)
                    .map(|(s, v)| v.check(s, 26))
                    .unwrap();
                assert_eq!(res.is_ok(), inclusive, "{} at {edge}", spec.name);
                if let Err(e) = res {
                    assert_eq!(e.fields, [spec.name]);
                    assert!(e.message.starts_with(spec.name), "{e}");
                }
            }
        }
    }

    #[test]
    fn the_checks_across_fields_name_every_field_involved() {
        type Change = Box<dyn Fn(&mut Config)>;
        let cases: Vec<(Change, &[&str])> = vec![
            (
                Box::new(|c| c.timing.time_step = 3.0),
                &["decision_period", "time_step"],
            ),
            (
                Box::new(|c| c.world.mission_time = 0.05),
                &["time_step", "mission_time"],
            ),
            (
                Box::new(|c| c.world.area_side = 0.4),
                &["speed", "time_step", "area_side"],
            ),
            (Box::new(|c| c.world.area_side = 300.0), &["sensing_range", "area_side"]),
            (Box::new(|c| c.links.comm_range = 1e9), &["comm_range", "area_side"]),
            (
                Box::new(|c| c.team.drone_speeds = Some(vec![0.0; 26])),
                &["drone_speeds"],
            ),
            (
                Box::new(|c| c.team.drone_speeds = Some(vec![1.0; 3])),
                &["drone_speeds", "drones"],
            ),
            (
                Box::new(|c| {
                    c.target.target_start = TargetStart::Fixed;
                    c.target.target_start_time = 2500.0
                }),
                &["target_start_time", "mission_time"],
            ),
            (
                Box::new(|c| {
                    c.links.radio = Radio::LogDistance;
                    c.links.tx_power_dbm = 500.0
                }),
                &["radio", "tx_power_dbm", "rx_threshold_dbm"],
            ),
        ];
        for (change, fields) in cases {
            let mut cfg = Config::default();
            change(&mut cfg);
            let err = cfg.validate().unwrap_err();
            assert_eq!(err.fields, fields, "{err}");
            assert!(err.message.starts_with(fields[0]), "{err}");
        }
    }

    #[test]
    fn the_run_request_is_checked_in_one_place() {
        let mut cfg = Config::default();
        assert!(check_request(&cfg, 0, 10, None).is_ok());
        cfg.target.target_start = TargetStart::Uniform;
        assert_eq!(
            check_request(&cfg, 0, 10, None).unwrap_err().fields[0],
            "target_duration"
        );
        assert_eq!(
            check_request(&cfg, 0, 10, Some(1e9)).unwrap_err().fields,
            ["target_duration", "mission_time"]
        );
        assert!(check_request(&cfg, 0, 10, Some(300.0)).is_ok());
        assert_eq!(
            check_request(&cfg, u64::MAX, 2, Some(300.0)).unwrap_err().fields,
            ["first_run", "runs"]
        );
        for td in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert_eq!(
                check_request(&cfg, 0, 1, Some(td)).unwrap_err().fields,
                ["target_duration"]
            );
        }
        let mut cfg = Config::paper("detect_then_deliver", 6);
        cfg.target.targets = 3;
        assert_eq!(check_scenario(&cfg).unwrap_err().fields, ["targets", "planner"]);
        cfg.planner = "nope".into();
        assert_eq!(check_scenario(&cfg).unwrap_err().fields, ["planner"]);
    }

    #[test]
    fn a_long_value_is_shortened_in_the_message() {
        let err = ConfigError::new(&["x"], "9".repeat(10_000), "is too long", "short");
        assert!(err.message.len() < 120 && err.value.ends_with("..."), "{}", err.message);
    }
}
