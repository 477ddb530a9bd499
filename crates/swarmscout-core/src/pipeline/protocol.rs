//! Protocol network (`network = "protocol"`): the messages of every increment, the planners'
//! decisions from each drone's own view, and notification along the drones' own routes. The
//! views come from the engine's model ([`crate::network::protocol::Model`]) or from outside
//! ([`Mission::use_external_views`]); the rest is the same code for both.

use super::detect::Sensing;
use crate::config::{Config, Info};
use crate::mission::{radio_links, Mission};
use crate::network::protocol::{heard_at, Air, Heard, Model, Places, Views, BS_HOP, NO_ROUTE};
use crate::planners::{Known, Own, Planner, View};
use crate::radio::Links;
use crate::rng::Rng;
use crate::swarm::Swarm;

/// A mission's protocol network: its views, who sends the notification when, and the
/// scratch of the decisions.
pub(crate) struct Protocol {
    /// The engine's model; `None` when the views are given from outside.
    pub model: Option<Model>,
    pub views: Views,
    /// When each drone that knows sends the notification next (infinity: it does not know).
    pub next_try: Vec<f64>,
    /// Notifications sent so far (the counter of their random draws).
    pub tries: u64,
    /// The deciding drone's picture of the swarm.
    picture: Picture,
    headings: Vec<f64>,
}

/// A deciding drone's picture of the swarm, and its scratch.
struct Picture {
    belief: Swarm,
    knows: Vec<bool>,
    due: Vec<bool>,
    /// Where a drone that the deciding drone knows nothing of is placed: beyond every range.
    park: f64,
}

impl Picture {
    /// Starts drone `i`'s picture of the swarm: every other drone parked beyond every range,
    /// until [`place`](Self::place) puts the drones it heard of where it heard them.
    fn start(&mut self, truth: &Swarm, knows: &[bool], i: usize) {
        let b = &mut self.belief;
        b.x.fill(self.park);
        b.y.fill(self.park);
        b.speed.fill(0.0);
        self.knows.fill(false);
        self.own(truth, knows, i);
    }

    /// Drone `i` in its own picture as it is, the only one due.
    fn own(&mut self, truth: &Swarm, knows: &[bool], i: usize) {
        let b = &mut self.belief;
        self.due.fill(false);
        b.x[i] = truth.x[i];
        b.y[i] = truth.y[i];
        b.heading[i] = truth.heading[i];
        b.ux[i] = truth.ux[i];
        b.uy[i] = truth.uy[i];
        b.speed[i] = truth.speed[i];
        self.knows[i] = knows[i];
        self.due[i] = true;
    }

    /// Drone `i`'s picture from the engine's `model` at `t`: as [`start`](Self::start) and then
    /// [`place`](Self::place) for every drone it knows of would make it, in one pass (a drone
    /// it knows nothing of parked where it is met; the loop over slices cut to the team's size,
    /// which spares the bounds checks of eight arrays per drone).
    fn start_known(
        &mut self,
        model: &Model,
        truth: &Swarm,
        knows_now: &[bool],
        i: usize,
        t: f64,
        dead_reckoning: bool,
    ) {
        let park = self.park;
        let (hellos, tcs) = model.rows(i);
        let n = hellos.len();
        let b = &mut self.belief;
        let (x, y, heading) = (&mut b.x[..n], &mut b.y[..n], &mut b.heading[..n]);
        let (ux, uy, speed, knows) = (&mut b.ux[..n], &mut b.uy[..n], &mut b.speed[..n], &mut self.knows[..n]);
        for (j, (a, c)) in hellos.iter().zip(&tcs[..n]).enumerate() {
            let Some(h) = model.newest(a, c, t).filter(|_| j != i) else {
                (x[j], y[j], speed[j], knows[j]) = (park, park, 0.0, false);
                continue;
            };
            (heading[j], ux[j], uy[j], speed[j]) = (h.heading, h.ux, h.uy, h.speed);
            (x[j], y[j]) = heard_at(h, t, dead_reckoning);
            knows[j] = h.knows;
        }
        self.own(truth, knows_now, i);
    }

    /// Drone `j` as heard in `h`, moved on to `t` along the heard heading and speed when
    /// `dead_reckoning`.
    #[inline]
    fn place(&mut self, j: usize, h: &Heard, t: f64, dead_reckoning: bool) {
        let b = &mut self.belief;
        (b.heading[j], b.ux[j], b.uy[j]) = (h.heading, h.ux, h.uy);
        b.speed[j] = h.speed;
        (b.x[j], b.y[j]) = heard_at(h, t, dead_reckoning);
        self.knows[j] = h.knows;
    }
}

impl Protocol {
    pub fn new(cfg: &Config, seed: u64, run: u64) -> Self {
        let n = cfg.team.drones;
        let far = cfg
            .max_comm_range()
            .max(cfg.links.comm_range)
            .max(cfg.sensing.sensing_range)
            .max(cfg.links.bs_range);
        let side = cfg.world.area_side;
        Protocol {
            model: Some(Model::new(cfg, seed, run)),
            views: Views::empty(n),
            next_try: vec![f64::INFINITY; n],
            tries: 0,
            picture: Picture {
                belief: Swarm::at(n, 0.0, 0.0),
                knows: vec![false; n],
                due: vec![false; n],
                park: -(side + 4.0 * (far + side)),
            },
            headings: vec![0.0; n],
        }
    }

    /// The headings of the due drones, each from its own view (in index order, so the
    /// planner's random draws come in the order of one decision over the truth).
    #[allow(clippy::too_many_arguments)]
    pub fn decide<P: Planner>(
        &mut self,
        cfg: &Config,
        t: f64,
        truth: &Swarm,
        due: &[bool],
        knows: &[bool],
        planner: &mut P,
        headings: &mut [f64],
        rng: &mut Rng,
    ) {
        let routes = planner.reacts_to_detection();
        if let Some(model) = self.model.as_mut() {
            for i in (0..truth.len()).filter(|&i| due[i] && routes && knows[i]) {
                (self.views.next_hop[i], self.views.hops[i]) = model.route(i, t);
            }
        }
        // a planner that reads only the others' positions decides from those the drone knows,
        // without a picture (the engine's model; views from outside make the picture)
        let from_positions = self.model.is_some() && planner.decides_from_positions(cfg, truth.len());
        for i in 0..truth.len() {
            if !due[i] {
                continue;
            }
            let me = Own::of(truth, i);
            // what the drone knows, in the engine's model (views from outside make the picture)
            let known = self.model.as_ref().map(|model| Known::Tables {
                model,
                me: i,
                t,
                dead_reckoning: cfg.network.dead_reckoning,
            });
            if let (true, Some(known)) = (from_positions, &known) {
                headings[i] = planner.decide_from_positions(cfg, me, known).unwrap_or(me.heading);
                continue;
            }
            // a decision that keeps the heading whatever the drone knows needs no picture
            if planner.keeps_heading(cfg, me) {
                headings[i] = me.heading;
                continue;
            }
            // ... or on the picture its tables would make, as the planner can tell from them
            if known.is_some_and(|known| planner.keeps_heading_known(cfg, me, &known)) {
                headings[i] = me.heading;
                continue;
            }
            // drone i's picture of the swarm: itself as it is, the others as it heard of them
            // (the engine's tables read in place, or the views given from outside)
            let (pic, dr) = (&mut self.picture, cfg.network.dead_reckoning);
            match self.model.as_ref() {
                Some(model) => pic.start_known(model, truth, knows, i, t, dr),
                None => {
                    pic.start(truth, knows, i);
                    for h in &self.views.heard[i] {
                        pic.place(h.id as usize, h, t, dr);
                    }
                }
            }
            self.headings.copy_from_slice(&pic.belief.heading);
            let view = View {
                cfg,
                t,
                swarm: &pic.belief,
                due: &pic.due,
                knows: &pic.knows,
                bs: cfg.bs(),
                next_hop: Some(&self.views.next_hop),
            };
            planner.decide(&view, &mut self.headings, rng);
            headings[i] = self.headings[i];
        }
    }
}

impl<P: Planner> Mission<P> {
    /// The protocol messages sent in increment `inc`, `[ts, te)`, in time order (engine views).
    pub(crate) fn exchange(&mut self, inc: u64, te: f64) {
        let Some(p) = self.proto.as_deref_mut() else {
            return;
        };
        let Some(model) = p.model.as_mut() else {
            return;
        };
        let spread = self.cfg.notify.info == Info::Component;
        let n = self.swarm.len();
        let w = &mut self.work;
        while let Some((hello, from, t)) = model.next_emission(te) {
            let s = &self.swarm;
            let places = Places::flying(&w.ax, &w.ay, &w.at, s, t);
            let me = if from < n {
                // the swarm keeps every heading with its unit vector, as `Heard::new` computes it
                let (x, y) = places.at(from);
                Heard {
                    id: from as u32,
                    x,
                    y,
                    heading: s.heading[from],
                    speed: s.speed[from],
                    t,
                    knows: w.knows[from],
                    ux: s.ux[from],
                    uy: s.uy[from],
                }
            } else {
                let (bx, by) = self.cfg.bs();
                Heard::new(from as u32, (bx, by), 0.0, 0.0, t, false)
            };
            let sends = from == n || w.active[from];
            if !sends {
                model.skip(hello, from);
                continue;
            }
            radio_links!(self, &w.active, inc, |links| {
                let mut air = Air {
                    places,
                    links,
                    knows: &mut w.knows,
                    spread,
                };
                if hello {
                    model.hello(from, me, &mut air)
                } else {
                    model.topology(from, me, &mut air)
                }
            });
        }
    }

    /// Notification of increment `inc` (ending at `te`) over the protocol network: every
    /// drone that knows sends it along its own route when its retry time comes; returns
    /// whether the BS has it.
    pub(crate) fn notify_protocol(&mut self, inc: u64, te: f64, sensing: Sensing) -> bool {
        // no drone knows of the target before its first detection
        if !self.progress.detected {
            return false;
        }
        let n = self.swarm.len();
        let first_at = sensing.first.map(|f| f.t_check);
        let retry = self.cfg.network.notify_retry_interval;
        let per_hop = self.cfg.network.per_hop_delay;
        let Some(p) = self.proto.as_deref_mut() else {
            return false;
        };
        let w = &mut self.work;
        // whether a drone sends in this increment (a retry a second, by default: most send none)
        let mut sends = false;
        for i in 0..n {
            if w.knows[i] && w.active[i] {
                if p.next_try[i] == f64::INFINITY {
                    p.next_try[i] = first_at.unwrap_or(te);
                }
                sends |= p.next_try[i] <= te;
            }
        }
        let Some(model) = p.model.as_mut().filter(|_| sends) else {
            return false;
        };
        let s = &self.swarm;
        let mut best: Option<(f64, i64, bool)> = None;
        radio_links!(self, &w.active, inc, |links| {
            let (bx, by) = links.bs();
            for i in 0..n {
                while w.knows[i] && w.active[i] && p.next_try[i] <= te {
                    let t0 = p.next_try[i];
                    p.next_try[i] = t0 + retry;
                    let seq = p.tries;
                    p.tries += 1;
                    // hop by hop, each drone forwarding along its own route as it stands
                    let (mut cur, mut t, mut hops) = (i, t0, 0i64);
                    let delivered = loop {
                        if hops > n as i64 {
                            break None;
                        }
                        let (nh, _) = model.route(cur, t);
                        if nh == NO_ROUTE {
                            break None;
                        }
                        let at = |j: usize| Places::flying(&w.ax, &w.ay, &w.at, s, t).at(j);
                        let (xc, yc) = at(cur);
                        let (to, linked) = if nh == BS_HOP {
                            (n, links.bs_link(cur, dist2(xc, yc, bx, by)))
                        } else {
                            let j = nh as usize;
                            let (xj, yj) = at(j);
                            (j, links.active(j) && links.link(cur, j, dist2(xc, yc, xj, yj)))
                        };
                        if !linked || model.notification_lost(seq, i, cur, to) {
                            break None;
                        }
                        t += per_hop;
                        hops += 1;
                        if nh == BS_HOP {
                            break Some(t);
                        }
                        cur = nh as usize;
                    };
                    if let Some(t) = delivered {
                        if best.is_none_or(|b| t < b.0) {
                            best = Some((t, hops, first_at == Some(t0)));
                        }
                    }
                }
            }
        });
        match best {
            Some((t, hops, immediate)) => {
                self.rec.t_notify = t - self.target.start;
                self.rec.hops = hops;
                self.rec.immediate = immediate;
                true
            }
            None => false,
        }
    }

    /// The headings of this decision from each due drone's view.
    pub(crate) fn decide_from_views(&mut self, t: f64) {
        let p = self.proto.as_deref_mut().expect("a protocol network");
        let w = &mut self.work;
        p.decide(
            &self.cfg,
            t,
            &self.swarm,
            &w.due,
            &w.knows,
            &mut self.planner,
            &mut w.headings,
            &mut self.rng,
        );
    }
}

#[inline]
fn dist2(x0: f64, y0: f64, x1: f64, y1: f64) -> f64 {
    let (dx, dy) = (x1 - x0, y1 - y0);
    dx * dx + dy * dy
}
