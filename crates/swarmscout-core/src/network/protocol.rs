//! The protocol network (`network = "protocol"`): what each drone knows of the others and of
//! the routes, learnt from messages instead of read from the truth.
//!
//! - Every drone (and the BS) sends a hello every `hello_interval`, up to `jitter` of it early
//!   (OLSR's jitter), with its position, heading, speed and whether it knows of the target. The
//!   drones the radio links to it at that instant receive it, each reception lost with
//!   probability `message_loss`; an entry not refreshed within `neighbor_hold_time` expires.
//! - Every drone sends a topology message every `tc_interval` with its state and its neighbour
//!   table; it is flooded over the links that exist at its sending instant, each drone relaying
//!   it once, `per_hop_delay` per hop, each reception lossy; it expires after `tc_hold_time`.
//! - A drone's routes are the shortest-hop paths over the links it knows: its own neighbour
//!   table and the neighbour tables of the topology messages it holds.
//! - With `tc_senders = "mpr"`, as OLSR: a hello also lists the drones its sender holds a hello
//!   of and the neighbours it chose as multipoint relays (MPRs: few neighbours that reach every
//!   drone two hops away, chosen as RFC 3626 section 8.3.1 does); a link counts once each end
//!   is listed by the other's hello; only a drone chosen as MPR sends topology messages, and
//!   they list the neighbours that chose it; the routes are over the symmetric links, the
//!   neighbours' hellos (two hops) and those lists. The BS takes part as a node: it hears
//!   hellos, chooses MPRs and can be chosen.
//! - A topology message is kept once; a drone holds, of each originator, the index of the
//!   last message that reached it (an originator sends in time order, so it is the newest by
//!   sending time, as a drone keeps them), and a copy of its sender's state beside its hellos',
//!   so that a decision reads what it knows from two contiguous rows.
//!
//! [`Views`] is what the planners and notifications read, whoever fills it: the [`Model`] here,
//! or the outside (a network simulator), through the same type.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use crate::config::{Config, NetworkConfig, TcSenders};
use crate::radio::Links;
use crate::rng::{Key, KeyStream};
use crate::swarm::Swarm;

/// `next_hop` of a drone without a route to the BS.
pub const NO_ROUTE: i64 = -1;
/// `next_hop` of a drone whose next hop is the BS itself.
pub const BS_HOP: i64 = -2;

/// What a drone heard of drone `id`: that drone's state at the instant `t` it sent it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Heard {
    pub id: u32,
    /// Position (m), heading (rad) and speed (m/s) at `t`.
    pub x: f64,
    pub y: f64,
    pub heading: f64,
    pub speed: f64,
    /// When the state was the sender's (mission time, s).
    pub t: f64,
    /// Whether the sender knew of the target.
    pub knows: bool,
    /// The unit vector of `heading`, `(cos, sin)` as [`Heard::new`] computes them (carried so
    /// that a picture of the swarm needs no trigonometry).
    pub ux: f64,
    pub uy: f64,
}

/// Where a drone heard in `h` is at `t`: where it was heard, or, when `dead_reckoning`, moved
/// on along the heard heading and speed.
#[inline(always)]
pub fn heard_at(h: &Heard, t: f64, dead_reckoning: bool) -> (f64, f64) {
    if dead_reckoning {
        let d = h.speed * (t - h.t);
        (h.x + d * h.ux, h.y + d * h.uy)
    } else {
        (h.x, h.y)
    }
}

impl Heard {
    /// The state of drone `id` at `t`, with the unit vector of its heading.
    pub fn new(id: u32, (x, y): (f64, f64), heading: f64, speed: f64, t: f64, knows: bool) -> Self {
        let (uy, ux) = crate::math::sin_cos(heading);
        Heard {
            id,
            x,
            y,
            heading,
            speed,
            t,
            knows,
            ux,
            uy,
        }
    }
}

/// Every drone's view: what it heard of the other drones, and its route to the BS.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Views {
    /// For each drone, the drones it knows of (its neighbour table and, beyond it, the
    /// originators of the topology messages it holds), each once, in index order.
    pub heard: Vec<Vec<Heard>>,
    /// For each drone, its next hop toward the BS: a drone index, [`BS_HOP`] or [`NO_ROUTE`].
    pub next_hop: Vec<i64>,
    /// For each drone, its hop count to the BS over its route (-1: no route).
    pub hops: Vec<i64>,
}

impl Views {
    /// `n` drones that know of nobody and have no route.
    pub fn empty(n: usize) -> Self {
        Views {
            heard: vec![Vec::new(); n],
            next_hop: vec![NO_ROUTE; n],
            hops: vec![-1; n],
        }
    }

    /// Checks views given from outside for `n` drones: one table and one route per drone,
    /// known drone indices, finite states, a next hop that is a drone, the BS or none.
    pub fn check(&self, n: usize) -> Result<(), String> {
        if self.heard.len() != n || self.next_hop.len() != n || self.hops.len() != n {
            return Err(format!(
                "views: {} neighbour tables, {} next hops and {} hop counts for {n} drones; give one of each per drone",
                self.heard.len(),
                self.next_hop.len(),
                self.hops.len()
            ));
        }
        for (i, table) in self.heard.iter().enumerate() {
            for h in table {
                if h.id as usize >= n || h.id as usize == i {
                    return Err(format!(
                        "neighbours: drone {i} lists drone `{}`; entries name another drone, 0 to {}",
                        h.id,
                        n - 1
                    ));
                }
                if ![h.x, h.y, h.heading, h.speed, h.t].iter().all(|v| v.is_finite()) || h.speed < 0.0 {
                    return Err(format!(
                        "neighbours: drone {i}'s entry for drone {} is not a finite state (x, y, heading, speed >= 0, t)",
                        h.id
                    ));
                }
            }
        }
        for (i, (&nh, &h)) in self.next_hop.iter().zip(&self.hops).enumerate() {
            let ok_hop = nh == NO_ROUTE || nh == BS_HOP || (0..n as i64).contains(&nh) && nh != i as i64;
            if !ok_hop {
                return Err(format!(
                    "next_hop: `{nh}` for drone {i}; a next hop is another drone (0 to {}), -2 for the BS, or -1 for no route",
                    n - 1
                ));
            }
            let ok_count = match nh {
                NO_ROUTE => h == -1,
                BS_HOP => h == 1,
                _ => h >= 2,
            };
            if !ok_count {
                return Err(format!(
                    "hops: `{h}` for drone {i} with next hop `{nh}`; -1 without a route, 1 through the BS, >= 2 through a drone"
                ));
            }
        }
        Ok(())
    }
}

/// A topology message: its originator's state and its neighbour table at the sending instant.
#[derive(Clone, Copy, Debug)]
struct Tc {
    state: Heard,
    /// Its neighbours: the bits of `words[start .. start + Model::width]` in [`Model::words`].
    start: u32,
    /// Whether the BS was among them.
    bs: bool,
}

/// The kinds of message, for their random draws.
#[derive(Clone, Copy)]
enum Kind {
    Hello = 1,
    Topology = 2,
    Notification = 3,
}

/// The key word of a draw for message kind `kind` from `from` (a drone, or the BS as `n`).
#[inline]
fn word(kind: Kind, from: usize, relay: usize) -> u64 {
    ((kind as u64) << 42) | ((relay as u64) << 21) | from as u64
}

const NONE: u32 = u32::MAX;

/// The state held where nothing was received (never fresh).
const UNHEARD: Heard = Heard {
    id: u32::MAX,
    x: 0.0,
    y: 0.0,
    heading: 0.0,
    speed: 0.0,
    t: f64::NEG_INFINITY,
    knows: false,
    ux: 1.0,
    uy: 0.0,
};

/// Where the drones are at one instant `t`: each flies straight on from `(x, y)` at time
/// `since`, at `speed` along `(ux, uy)`. A position is computed when a message reads it (a
/// message in a window reads few), as the engine's stepping computes it.
#[derive(Clone, Copy, Debug)]
pub struct Places<'a> {
    pub x: &'a [f64],
    pub y: &'a [f64],
    pub since: &'a [f64],
    pub speed: &'a [f64],
    pub ux: &'a [f64],
    pub uy: &'a [f64],
    pub t: f64,
}

impl<'a> Places<'a> {
    /// The drones of `swarm` at `t`, each flying on from `(x, y)` at time `since` (the
    /// engine's positions at the last turn, as its stepping keeps them).
    #[inline]
    pub fn flying(x: &'a [f64], y: &'a [f64], since: &'a [f64], swarm: &'a Swarm, t: f64) -> Self {
        Places {
            x,
            y,
            since,
            speed: &swarm.speed,
            ux: &swarm.ux,
            uy: &swarm.uy,
            t,
        }
    }

    /// Drones standing at `(x, y)` (`zeros`: as many zeros).
    pub fn still(x: &'a [f64], y: &'a [f64], zeros: &'a [f64]) -> Self {
        Places {
            x,
            y,
            since: zeros,
            speed: zeros,
            ux: zeros,
            uy: zeros,
            t: 0.0,
        }
    }

    /// Drone `j`'s position at `t`.
    #[inline(always)]
    pub fn at(&self, j: usize) -> (f64, f64) {
        let d = self.speed[j] * (self.t - self.since[j]);
        (self.x[j] + d * self.ux[j], self.y[j] + d * self.uy[j])
    }
}

/// The medium of one message: every drone's position at its sending instant, the radio then,
/// and who knows of the target (updated when `spread`: knowledge travels in the messages).
pub struct Air<'a, L> {
    pub places: Places<'a>,
    pub links: &'a L,
    pub knows: &'a mut [bool],
    pub spread: bool,
}

/// How far (as a fraction of the disc's range) two drones may close or open their distance
/// within one [`Window`]: its length is this much of the range over their top speeds.
const WINDOW_SLACK: f64 = 0.1;
/// A window's margin beyond the drones' travel, for the rounding of positions: this much of a
/// metre, and this fraction of the area's side and the range (the positions' magnitudes).
const WINDOW_EPS: (f64, f64) = (1e-6, 1e-9);

/// The links of one disc graph over a window of time, found once for the messages sent in it.
///
/// A drone never moves faster than its top speed, so from the distances at the window's start
/// a pair whose distance is farther than its travel in the window from the range is linked,
/// or unlinked, at every instant of the window; only the pairs near the range (`maybe`) are
/// tested at a message's own instant, as a message without the window would test every pair.
#[derive(Clone, Debug, Default)]
struct Window {
    /// The window: messages sent in `[start, end]` (none yet: an empty window).
    start: f64,
    end: f64,
    /// Per drone, `width` words each: the drones it is linked to throughout the window, and
    /// the drones whose link must be tested at the instant.
    sure: Vec<u64>,
    maybe: Vec<u64>,
    /// The components of the sure links: each drone's, and each component's drones (`width`
    /// words each). A message without loss reaches its sender's component at its instant:
    /// these components, joined by the links of `maybe` that hold then.
    comp: Vec<u32>,
    members: Vec<u64>,
    /// Per component (`width` words each): its drones with a `maybe` link out of it, the only
    /// ones whose links can join another component to a message's.
    rim: Vec<u64>,
}

impl Window {
    /// The components of the sure links, numbered in the order of their lowest drone, and
    /// each component's rim (`n` drones, `w` words a set; `queue`: scratch).
    fn components(&mut self, n: usize, w: usize, queue: &mut Vec<usize>) {
        let win = self;
        win.comp.clear();
        win.comp.resize(n, NONE);
        win.members.clear();
        let mut c = 0;
        for first in 0..n {
            if win.comp[first] != NONE {
                continue;
            }
            win.members.resize((c as usize + 1) * w, 0);
            win.comp[first] = c;
            queue.clear();
            queue.push(first);
            while let Some(u) = queue.pop() {
                win.members[c as usize * w + u / 64] |= 1 << (u % 64);
                for word in 0..w {
                    let mut next = win.sure[u * w + word];
                    while next != 0 {
                        let v = word * 64 + next.trailing_zeros() as usize;
                        next &= next - 1;
                        if win.comp[v] == NONE {
                            win.comp[v] = c;
                            queue.push(v);
                        }
                    }
                }
            }
            c += 1;
        }
        win.rim.clear();
        win.rim.resize(c as usize * w, 0);
        for r in 0..n {
            let c = win.comp[r] as usize;
            let out = (0..w).any(|word| win.maybe[r * w + word] & !win.members[c * w + word] != 0);
            if out {
                win.rim[c * w + r / 64] |= 1 << (r % 64);
            }
        }
    }
}

/// The engine's protocol model: every drone's neighbour table and topology messages.
#[derive(Clone, Debug)]
pub struct Model {
    n: usize,
    p: NetworkConfig,
    /// The draws of the jitter and of the losses (the run's keys, chained once).
    jitter: KeyStream,
    loss: KeyStream,
    /// `hello[i * (n + 1) + j]`: the last hello drone `i` received from `j` (`j = n`: the BS).
    /// (`t` is -infinity where none was received: never fresh.)
    hello: Vec<Heard>,
    /// `tc[i * n + j]`: the latest topology message from `j` that drone `i` received (in
    /// `msgs`; `NONE`: none), and its sender's state (`t` -infinity: none, never fresh).
    tc: Vec<u32>,
    tc_state: Vec<Heard>,
    msgs: Vec<Tc>,
    /// The neighbour sets of the messages, `width` 64-bit words each.
    words: Vec<u64>,
    width: usize,
    /// The next hello and topology message of each drone (and, for hellos, of the BS, last).
    next_hello: Vec<f64>,
    hello_seq: Vec<u64>,
    next_tc: Vec<f64>,
    tc_seq: Vec<u64>,
    /// The next message of every schedule, hellos and topology messages apart, each a heap
    /// whose least is sent first: `(time, sender)`, ties by sender. The times are kept as their
    /// bits: every time is positive, and the bits of positive floats are in their order
    /// (whole-number comparisons, cheaper than floats').
    due: [BinaryHeap<Reverse<(u64, u32)>>; 2],
    /// Each drone's top speed (m/s), and the links of the current window (disc graphs only).
    vmax: Vec<f64>,
    window: Window,
    /// The windows' margin for rounding (m, see [`WINDOW_EPS`]).
    window_eps: f64,
    /// Scratch of the searches.
    queue: Vec<usize>,
    seen: Vec<bool>,
    first: Vec<i64>,
    depth: Vec<i64>,
    /// The positions at a window's start.
    px: Vec<f64>,
    py: Vec<f64>,
    /// A bit matrix of links, `width` words per drone, and a bit set of drones.
    adj: Vec<u64>,
    bits: Vec<u64>,
    mask: Vec<u64>,
    /// `tc_senders = "mpr"`, read at every message (the rest of these fields are empty
    /// otherwise).
    mpr: bool,
    /// Words of a set over the drones and the BS (bit `n`).
    wb: usize,
    /// `hseq[i * (n + 1) + j]`: which hello of `j` the one `i` holds is (rows for the BS too).
    hseq: Vec<u64>,
    /// The last `ring_k` hellos of each sender (the BS last): the hello's number, and the set
    /// of the drones its sender held a hello of then and the set of its MPRs, `wb` words each.
    ring_k: usize,
    ring_seq: Vec<u64>,
    ring: Vec<u64>,
    /// Scratch of the MPR choice: six sets of `wb` words, and the symmetric neighbours with
    /// where their hellos are in `ring`.
    sets: Vec<u64>,
    n1: Vec<(usize, usize)>,
}

impl Model {
    pub fn new(cfg: &Config, seed: u64, run: u64) -> Self {
        let n = cfg.team.drones;
        let p = cfg.network.clone();
        let p_mpr = p.tc_senders == TcSenders::Mpr;
        let mut m = Model {
            n,
            p,
            jitter: KeyStream::new(seed, run, Key::Jitter),
            loss: KeyStream::new(seed, run, Key::Message),
            hello: vec![UNHEARD; (n + 1) * (n + 1)],
            tc: vec![NONE; n * n],
            tc_state: vec![UNHEARD; n * n],
            msgs: Vec::new(),
            words: Vec::new(),
            width: n.div_ceil(64),
            next_hello: vec![0.0; n + 1],
            hello_seq: vec![0; n + 1],
            next_tc: vec![0.0; n],
            tc_seq: vec![0; n],
            due: [BinaryHeap::with_capacity(n + 1), BinaryHeap::with_capacity(n)],
            vmax: cfg.team.drone_speeds.clone().unwrap_or_else(|| vec![cfg.team.speed; n]),
            window: Window {
                start: f64::INFINITY,
                end: f64::NEG_INFINITY,
                ..Window::default()
            },
            window_eps: WINDOW_EPS.0 + WINDOW_EPS.1 * (cfg.world.area_side + cfg.links.comm_range),
            queue: Vec::with_capacity(n + 1),
            seen: vec![false; n + 1],
            first: vec![NO_ROUTE; n + 1],
            depth: vec![0; n + 1],
            px: Vec::with_capacity(n),
            py: Vec::with_capacity(n),
            adj: Vec::new(),
            bits: Vec::new(),
            mask: Vec::new(),
            mpr: p_mpr,
            wb: (n + 1).div_ceil(64),
            hseq: Vec::new(),
            ring_k: 0,
            ring_seq: Vec::new(),
            ring: Vec::new(),
            sets: Vec::new(),
            n1: Vec::new(),
        };
        if m.mpr {
            m.ring_k = ring_slots(&m.p, cfg.world.mission_time, cfg.timing.time_step);
            m.hseq = vec![u64::MAX; (n + 1) * (n + 1)];
            m.ring_seq = vec![u64::MAX; (n + 1) * m.ring_k];
            m.ring = vec![0; (n + 1) * m.ring_k * 2 * m.wb];
            m.sets = vec![0; 6 * m.wb];
            m.n1 = Vec::with_capacity(n + 1);
        }
        for i in 0..=n {
            m.next_hello[i] = m.emission(Kind::Hello, i, 0);
            m.schedule(Kind::Hello, i);
        }
        for i in 0..n {
            m.next_tc[i] = m.emission(Kind::Topology, i, 0);
            m.schedule(Kind::Topology, i);
        }
        m
    }

    /// Puts the next message of `kind` from `from` in the queue of [`next_emission`](Self::next_emission).
    fn schedule(&mut self, kind: Kind, from: usize) {
        let (t, rank) = match kind {
            Kind::Hello => (self.next_hello[from], 0),
            _ => (self.next_tc[from], 1),
        };
        // (seq + 1) x interval, at most half of an interval early: positive
        debug_assert!(t > 0.0);
        self.due[rank].push(Reverse((t.to_bits(), from as u32)));
    }

    /// Moves the schedule of `kind` from `from` on past message `seq`.
    fn advance(&mut self, kind: Kind, from: usize, seq: u64) {
        let t = self.emission(kind, from, seq + 1);
        match kind {
            Kind::Hello => {
                self.hello_seq[from] = seq + 1;
                self.next_hello[from] = t;
            }
            _ => {
                self.tc_seq[from] = seq + 1;
                self.next_tc[from] = t;
            }
        }
        // the message sent is the earliest of its kind (unless a caller sends out of turn): its
        // entry takes the next time in place, one sift down the heap (the order of the queue is
        // the total order of its entries, however the heap is kept)
        let q = &mut self.due[matches!(kind, Kind::Topology) as usize];
        let entry = Reverse((t.to_bits(), from as u32));
        if q.peek().is_some_and(|&Reverse((_, f))| f as usize == from) {
            if let Some(mut top) = q.peek_mut() {
                *top = entry;
            }
        } else {
            q.retain(|&Reverse((_, f))| f as usize != from);
            q.push(entry);
        }
    }

    /// When message `seq` of `kind` from `from` is sent: the end of its interval, up to
    /// `jitter` of the interval early.
    fn emission(&self, kind: Kind, from: usize, seq: u64) -> f64 {
        let every = match kind {
            Kind::Topology => self.p.tc_interval,
            _ => self.p.hello_interval,
        };
        let u = self.jitter.uniform(seq, word(kind, from, 0), 0);
        (seq + 1) as f64 * every - self.p.jitter * every * u
    }

    /// Whether one reception (`seq` of `kind` from `from`, relayed by `relay`, at `to`) is lost.
    #[inline]
    fn lost(&self, kind: Kind, seq: u64, from: usize, relay: usize, to: usize) -> bool {
        self.p.message_loss > 0.0 && self.loss.uniform(seq, word(kind, from, relay), to as u64) < self.p.message_loss
    }

    /// Whether hop `relay -> to` of notification `seq` from drone `from` is lost.
    #[inline]
    pub fn notification_lost(&self, seq: u64, from: usize, relay: usize, to: usize) -> bool {
        self.lost(Kind::Notification, seq, from, relay, to)
    }

    /// The message due now is not sent (its sender has not joined, or has left): only its
    /// schedule moves on.
    pub fn skip(&mut self, hello: bool, from: usize) {
        if hello {
            self.advance(Kind::Hello, from, self.hello_seq[from]);
        } else {
            self.advance(Kind::Topology, from, self.tc_seq[from]);
        }
    }

    /// The earliest message sent before `te` (drone or BS, and its time), if any; of messages
    /// due at one instant, hellos first, each kind in the order of its senders.
    pub fn next_emission(&self, te: f64) -> Option<(bool, usize, f64)> {
        let first = match (self.due[0].peek(), self.due[1].peek()) {
            (Some(&Reverse((h, i))), Some(&Reverse((c, _)))) if h <= c => (true, i, h),
            (_, Some(&Reverse((c, j)))) => (false, j, c),
            (Some(&Reverse((h, i))), None) => (true, i, h),
            (None, None) => return None,
        };
        let t = f64::from_bits(first.2);
        (t < te).then_some((first.0, first.1 as usize, t))
    }

    /// Drone (or, `from = n`, the BS) `from` sends its hello at `me.t`, from the state `me`,
    /// over `air`. Returns whether a receiver newly learnt of the target (under `air.spread`).
    pub fn hello<L: Links>(&mut self, from: usize, me: Heard, air: &mut Air<L>) -> bool {
        if self.mpr {
            return self.hello_mpr(from, me, air);
        }
        let (n, p, links) = (self.n, air.places, air.links);
        let seq = self.hello_seq[from];
        self.advance(Kind::Hello, from, seq);
        let mut learnt = false;
        if L::UNIFORM_DISC && from < n {
            // one disc, every drone active: its links of the window, tested at this instant
            // only where the window cannot tell
            self.reached_by(from, me.t, &p, links);
            for word in 0..self.width {
                let mut heard = self.mask[word];
                while heard != 0 {
                    let j = word * 64 + heard.trailing_zeros() as usize;
                    heard &= heard - 1;
                    if self.lost(Kind::Hello, seq, from, from, j) {
                        continue;
                    }
                    self.hello[j * (n + 1) + from] = me;
                    if air.spread && me.knows && !air.knows[j] {
                        air.knows[j] = true;
                        learnt = true;
                    }
                }
            }
            return learnt;
        }
        let at = if from < n { p.at(from) } else { links.bs() };
        for j in 0..n {
            if j == from || !links.active(j) || !self.receives(from, at, j, seq, &p, links) {
                continue;
            }
            self.hello[j * (n + 1) + from] = me;
            if air.spread && from < n && me.knows && !air.knows[j] {
                air.knows[j] = true;
                learnt = true;
            }
        }
        learnt
    }

    /// Drone `from` sends its topology message at `me.t`, flooded over `air`'s links then.
    pub fn topology<L: Links>(&mut self, from: usize, me: Heard, air: &mut Air<L>) -> bool {
        let (n, t, p, links) = (self.n, me.t, air.places, air.links);
        let seq = self.tc_seq[from];
        self.advance(Kind::Topology, from, seq);
        let start = self.words.len();
        let bs = if self.mpr {
            // the neighbours that chose it as MPR (a drone none chose sends nothing)
            let Some(bs) = self.selectors(from, t) else {
                return false;
            };
            bs
        } else {
            self.neighbour_list(from, t)
        };
        let msg = Tc {
            state: me,
            start: start as u32,
            bs,
        };
        let id = self.msgs.len() as u32;
        self.msgs.push(msg);
        // flood: every drone that receives it relays it once, over the links of the instant.
        // A relay's links are tested only toward the drones the message has not reached yet
        // (the others could not take it again), so each pair's link is decided at most once,
        // always as `link(lower index, higher index)`. `adj` marks the drones a relay may
        // reach: the active ones, or (one disc) those the window does not rule out.
        let w = self.width;
        let disc = L::UNIFORM_DISC;
        if disc {
            self.cover(t, &p, links);
            if self.p.message_loss == 0.0 {
                self.component(from, &p, links);
                return self.received(from, id, me.knows && air.spread, air.knows);
            }
        } else {
            self.adj.clear();
            self.adj.resize(w, 0);
            for a in (0..n).filter(|&a| links.active(a)) {
                self.adj[a / 64] |= 1 << (a % 64);
            }
        }
        self.bits.clear();
        self.bits.resize(w, 0);
        self.bits[from / 64] |= 1 << (from % 64);
        self.queue.clear();
        self.queue.push(from);
        let mut head = 0;
        while head < self.queue.len() {
            let r = self.queue[head];
            head += 1;
            let (xr, yr) = p.at(r);
            let relays = links.active(r);
            for word in 0..w {
                let (sure, reach) = if disc {
                    let (s, m) = (self.window.sure[r * w + word], self.window.maybe[r * w + word]);
                    (s, s | m)
                } else {
                    (0, self.adj[word])
                };
                let mut fresh = if relays { reach & !self.bits[word] } else { 0 };
                while fresh != 0 {
                    let k = word * 64 + fresh.trailing_zeros() as usize;
                    let bit = fresh & fresh.wrapping_neg();
                    fresh &= fresh - 1;
                    let linked = if sure & bit != 0 {
                        true
                    } else {
                        let (xk, yk) = p.at(k);
                        if r < k {
                            links.link(r, k, d2(xr, yr, xk, yk))
                        } else {
                            links.link(k, r, d2(xk, yk, xr, yr))
                        }
                    };
                    if !linked || self.lost(Kind::Topology, seq, from, r, k) {
                        continue;
                    }
                    self.bits[word] |= 1 << (k % 64);
                    self.queue.push(k);
                }
            }
        }
        self.received(from, id, me.knows && air.spread, air.knows)
    }

    /// Whether `j` (a drone, or the BS as `n`) receives hello `seq` of `from` (a drone or the
    /// BS, at `(xf, yf)`) over `links` with the positions `p`: linked then, and the reception
    /// not lost.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn receives<L: Links>(&self, from: usize, (xf, yf): (f64, f64), j: usize, seq: u64, p: &Places, links: &L) -> bool {
        let (n, (bx, by)) = (self.n, links.bs());
        let (xj, yj) = if j < n { p.at(j) } else { (bx, by) };
        let linked = if j == n {
            links.bs_link(from, d2(xf, yf, bx, by))
        } else if from == n {
            links.bs_link(j, d2(xj, yj, bx, by))
        } else {
            links.link(from, j, d2(xf, yf, xj, yj))
        };
        linked && !self.lost(Kind::Hello, seq, from, from, j)
    }

    /// Drone `from`'s neighbour table at `t` (the drones whose hello it still holds, 64 to a
    /// word) into `words`; returns whether it holds the BS's.
    #[inline(always)]
    fn neighbour_list(&mut self, from: usize, t: f64) -> bool {
        let n = self.n;
        let (row, hold) = (
            &self.hello[from * (n + 1)..(from + 1) * (n + 1)],
            self.p.neighbor_hold_time,
        );
        for chunk in row[..n].chunks(64) {
            let word = chunk
                .iter()
                .enumerate()
                .fold(0u64, |word, (b, h)| word | ((t - h.t <= hold) as u64) << b);
            self.words.push(word);
        }
        t - row[n].t <= hold
    }

    /// The drones of `bits` other than `from` received message `id` from `from` (each now
    /// holds it: it is the newest from `from`); those that did not know of the target learn
    /// of it when `tells`. Returns whether one did.
    fn received(&mut self, from: usize, id: u32, tells: bool, knows: &mut [bool]) -> bool {
        let state = self.msgs[id as usize].state;
        let n = self.n;
        self.bits[from / 64] &= !(1 << (from % 64));
        let mut learnt = false;
        for (word, &b) in self.bits.iter().enumerate() {
            let mut got = b;
            while got != 0 {
                let k = word * 64 + got.trailing_zeros() as usize;
                got &= got - 1;
                self.tc[k * n + from] = id;
                self.tc_state[k * n + from] = state;
                if tells {
                    learnt |= !knows[k];
                    knows[k] = true;
                }
            }
        }
        learnt
    }

    /// One disc graph, no loss: the drones a message from `from` reaches at the instant of the
    /// positions `p` (the window covering it), into `bits`, `from` among them: the
    /// component of `from` over the links then. It is the flood's set: without loss every
    /// drone linked to one reached is reached, whatever the order of the relays.
    fn component<L: Links>(&mut self, from: usize, p: &Places, links: &L) {
        let (w, win) = (self.width, &self.window);
        self.bits.clear();
        self.bits.resize(w, 0);
        self.queue.clear();
        // whole components of sure links at a time; each drone's near-range links tested once
        let c = win.comp[from] as usize;
        for word in 0..w {
            self.bits[word] |= win.members[c * w + word];
        }
        self.queue.push(from);
        let mut head = 0;
        // `queue`: the drones whose components joined, one per component
        while head < self.queue.len() {
            let c = win.comp[self.queue[head]] as usize;
            head += 1;
            for mw in 0..w {
                let mut m = win.rim[c * w + mw];
                while m != 0 {
                    let r = mw * 64 + m.trailing_zeros() as usize;
                    m &= m - 1;
                    let (xr, yr) = p.at(r);
                    for word in 0..w {
                        let mut near = win.maybe[r * w + word] & !self.bits[word];
                        while near != 0 {
                            let k = word * 64 + near.trailing_zeros() as usize;
                            near &= near - 1;
                            if self.bits[k / 64] & (1 << (k % 64)) != 0 {
                                continue;
                            }
                            let (xk, yk) = p.at(k);
                            let linked = if r < k {
                                links.link(r, k, d2(xr, yr, xk, yk))
                            } else {
                                links.link(k, r, d2(xk, yk, xr, yr))
                            };
                            if linked {
                                let ck = win.comp[k] as usize;
                                for cw in 0..w {
                                    self.bits[cw] |= win.members[ck * w + cw];
                                }
                                self.queue.push(k);
                            }
                        }
                    }
                }
            }
        }
    }

    /// One disc graph ([`Links::UNIFORM_DISC`]): the drones linked to drone `r` at `t` (itself
    /// excluded), as bits into `mask`: the window's sure links, and those of its pairs near
    /// the range that hold at `t`.
    #[inline(always)]
    fn reached_by<L: Links>(&mut self, r: usize, t: f64, p: &Places, links: &L) {
        self.cover(t, p, links);
        let (w, (xr, yr)) = (self.width, p.at(r));
        self.mask.clear();
        for word in 0..w {
            let mut m = self.window.sure[r * w + word];
            let mut maybe = self.window.maybe[r * w + word];
            while maybe != 0 {
                let j = word * 64 + maybe.trailing_zeros() as usize;
                let bit = maybe & maybe.wrapping_neg();
                maybe &= maybe - 1;
                let (xj, yj) = p.at(j);
                if links.link(r, j, d2(xr, yr, xj, yj)) {
                    m |= bit;
                }
            }
            self.mask.push(m);
        }
    }

    /// Makes the window hold `t` (a message's instant; `p`: the positions then): if it
    /// does not, a new window starts at `t`, its pairs classed from the distances at `t`.
    fn cover<L: Links>(&mut self, t: f64, p: &Places, links: &L) {
        let win = &mut self.window;
        if win.start <= t && t <= win.end {
            return;
        }
        let (xs, ys) = (&mut self.px, &mut self.py);
        xs.clear();
        ys.clear();
        for j in 0..self.n {
            let (x, y) = p.at(j);
            xs.push(x);
            ys.push(y);
        }
        let (n, w, r) = (self.n, self.width, links.reach());
        let top = self.vmax.iter().fold(0.0f64, |a, &v| a.max(v));
        let length = if top > 0.0 {
            WINDOW_SLACK * r / (2.0 * top)
        } else {
            f64::INFINITY
        };
        win.start = t;
        win.end = t + length;
        win.sure.clear();
        win.sure.resize(n * w, 0);
        win.maybe.clear();
        win.maybe.resize(n * w, 0);
        // a pair of top speeds `vi, vj` is linked throughout when its squared distance is at
        // most the first bound (none when negative), unlinked when beyond the second
        let eps = self.window_eps;
        let bounds = |vi: f64, vj: f64| {
            let travel = if top > 0.0 { (vi + vj) * length } else { 0.0 };
            let margin = travel + eps;
            let near = r - margin;
            (if near > 0.0 { near * near } else { -1.0 }, (r + margin) * (r + margin))
        };
        let vmax = &self.vmax;
        let same = vmax.iter().all(|&v| v == vmax[0]).then(|| bounds(vmax[0], vmax[0]));
        for i in 0..n {
            for j in i + 1..n {
                let (near2, far2) = same.unwrap_or_else(|| bounds(vmax[i], vmax[j]));
                let d = d2(xs[i], ys[i], xs[j], ys[j]);
                let (sure, out) = (d <= near2, d > far2);
                if out {
                    continue;
                }
                let rows = if sure { &mut win.sure } else { &mut win.maybe };
                rows[i * w + j / 64] |= 1 << (j % 64);
                rows[j * w + i / 64] |= 1 << (i % 64);
            }
        }
        if self.p.message_loss > 0.0 {
            // floods with loss go relay by relay: no components
            return;
        }
        win.components(n, w, &mut self.queue);
    }

    #[inline]
    fn fresh_hello(&self, i: usize, j: usize, t: f64) -> bool {
        t - self.hello[i * (self.n + 1) + j].t <= self.p.neighbor_hold_time
    }

    /// The topology message from `j` that drone `i` holds at `t`, if it is still fresh.
    #[inline]
    fn fresh_tc(&self, i: usize, j: usize, t: f64) -> Option<&Tc> {
        let id = self.tc[i * self.n + j];
        (id != NONE)
            .then(|| &self.msgs[id as usize])
            .filter(|m| t - m.state.t <= self.p.tc_hold_time)
    }

    /// What drone `i` knows of the others at `t`: for each drone, the newest of its hello and
    /// its topology message, if either is still held; into `out`.
    pub fn heard(&self, i: usize, t: f64, out: &mut Vec<Heard>) {
        out.clear();
        out.extend(self.known(i, t));
    }

    /// What drone `i` knows of the others at `t`, as [`heard`](Self::heard) lists it, without
    /// keeping it.
    pub fn known(&self, i: usize, t: f64) -> impl Iterator<Item = &Heard> {
        let (hellos, tcs) = self.rows(i);
        hellos
            .iter()
            .zip(tcs)
            .enumerate()
            .filter_map(move |(j, (a, c))| if j == i { None } else { self.newest(a, c, t) })
    }

    /// Drone `i`'s last hello and the state in its last topology message from each drone, by
    /// sender (either may be stale: see [`newest`](Self::newest)).
    #[inline]
    pub fn rows(&self, i: usize) -> (&[Heard], &[Heard]) {
        let n = self.n;
        (
            &self.hello[i * (n + 1)..i * (n + 1) + n],
            &self.tc_state[i * n..i * n + n],
        )
    }

    /// What a drone knows at `t` of the sender of hello `a` and of topology message `c`: the
    /// newer of the two still held, if either is.
    #[inline]
    pub fn newest<'a>(&self, a: &'a Heard, c: &'a Heard, t: f64) -> Option<&'a Heard> {
        let (h, held) = self.pick(a, c, t);
        held.then_some(h)
    }

    /// [`newest`](Self::newest) without a branch on the answer: the state it gives when either
    /// is held (`a` when neither is), and whether either is.
    #[inline(always)]
    pub fn pick<'a>(&self, a: &'a Heard, c: &'a Heard, t: f64) -> (&'a Heard, bool) {
        let (h, k) = (t - a.t <= self.p.neighbor_hold_time, t - c.t <= self.p.tc_hold_time);
        (if k && (!h || c.t > a.t) { c } else { a }, h || k)
    }

    /// Calls `f(x, y)` for every drone that drone `i` knows of at `t`, in index order, with
    /// where [`heard_at`] places it (`i` itself left out).
    #[inline(always)]
    pub fn for_each_known(&self, i: usize, t: f64, dead_reckoning: bool, mut f: impl FnMut(f64, f64)) {
        self.any_known(i, t, dead_reckoning, |_, x, y| {
            f(x, y);
            false
        });
    }

    /// [`for_each_known`](Self::for_each_known) with the state each position comes from,
    /// `f(state, x, y)`, until `f` says `true`; returns whether it did.
    #[inline(always)]
    pub fn any_known(
        &self,
        i: usize,
        t: f64,
        dead_reckoning: bool,
        mut f: impl FnMut(&Heard, f64, f64) -> bool,
    ) -> bool {
        let (hellos, tcs) = self.rows(i);
        for (j, (a, c)) in hellos.iter().zip(&tcs[..hellos.len()]).enumerate() {
            let (h, held) = self.pick(a, c, t);
            if held && j != i {
                let (x, y) = heard_at(h, t, dead_reckoning);
                if f(h, x, y) {
                    return true;
                }
            }
        }
        false
    }

    /// Drone `i`'s route at `t` over the links it knows: `(next hop, hops)` (see [`Views`]).
    pub fn route(&mut self, i: usize, t: f64) -> (i64, i64) {
        if self.mpr {
            return self.route_mpr(i, t);
        }
        let (n, w) = (self.n, self.width);
        if self.fresh_hello(i, n, t) {
            return (BS_HOP, 1);
        }
        // no route without a drone it knows to link to the BS
        if (0..n).all(|u| u == i || !self.fresh_tc(i, u, t).is_some_and(|m| m.bs)) {
            return (NO_ROUTE, -1);
        }
        // the links i knows: its own table, and the neighbour lists of the topology messages
        // it holds (links are symmetric); `bits`: the drones it knows to link to the BS
        self.adj.clear();
        self.adj.resize(n * w, 0);
        self.bits.clear();
        self.bits.resize(w, 0);
        for j in 0..n {
            if j != i && self.fresh_hello(i, j, t) {
                self.adj[i * w + j / 64] |= 1 << (j % 64);
                self.adj[j * w + i / 64] |= 1 << (i % 64);
            }
        }
        self.add_topology(i, t);
        self.search(i)
    }

    /// The lists of the topology messages drone `i` holds at `t` as links into `adj` (both
    /// ways), their originators that list the BS into `bits`; returns whether one does.
    #[inline(always)]
    fn add_topology(&mut self, i: usize, t: f64) -> bool {
        let (n, w) = (self.n, self.width);
        let mut ends = false;
        for u in (0..n).filter(|&u| u != i) {
            let Some(m) = self.fresh_tc(i, u, t).copied() else {
                continue;
            };
            if m.bs {
                self.bits[u / 64] |= 1 << (u % 64);
                ends = true;
            }
            for word in 0..w {
                let mut list = self.words[m.start as usize + word];
                self.adj[u * w + word] |= list;
                while list != 0 {
                    let v = word * 64 + list.trailing_zeros() as usize;
                    list &= list - 1;
                    self.adj[v * w + u / 64] |= 1 << (u % 64);
                }
            }
        }
        ends
    }

    /// The first drone of `bits` (those known to link to the BS) breadth-first from `i` over
    /// `adj`, in index order within each drone's links: `(next hop, hops)`.
    fn search(&mut self, i: usize) -> (i64, i64) {
        let w = self.width;
        // breadth-first from i, in index order within each drone's links
        self.seen.iter_mut().for_each(|s| *s = false);
        self.queue.clear();
        self.queue.push(i);
        self.seen[i] = true;
        let mut head = 0;
        while head < self.queue.len() {
            let u = self.queue[head];
            head += 1;
            for word in 0..w {
                let mut next = self.adj[u * w + word];
                while next != 0 {
                    let v = word * 64 + next.trailing_zeros() as usize;
                    next &= next - 1;
                    if self.seen[v] {
                        continue;
                    }
                    self.seen[v] = true;
                    self.first[v] = if u == i { v as i64 } else { self.first[u] };
                    self.depth[v] = if u == i { 1 } else { self.depth[u] + 1 };
                    if self.bits[v / 64] & (1 << (v % 64)) != 0 {
                        return (self.first[v], self.depth[v] + 1);
                    }
                    self.queue.push(v);
                }
            }
        }
        (NO_ROUTE, -1)
    }

    // ------------------------------------------------------------ tc_senders = "mpr"

    /// [`hello`](Self::hello) with `tc_senders = "mpr"`: the hello also carries the drones
    /// (and the BS) its sender holds a hello of and the MPRs it chooses now; the BS receives
    /// hellos too.
    fn hello_mpr<L: Links>(&mut self, from: usize, me: Heard, air: &mut Air<L>) -> bool {
        let (n, wb, p, links) = (self.n, self.wb, air.places, air.links);
        let (seq, t) = (self.hello_seq[from], me.t);
        self.advance(Kind::Hello, from, seq);
        self.choose_mprs(from, t);
        let slot = self.ring_slot(from, seq);
        self.ring_seq[slot] = seq;
        self.ring[slot * 2 * wb..(slot + 1) * 2 * wb].copy_from_slice(&self.sets[..2 * wb]);
        let mut learnt = false;
        let at = if from < n { p.at(from) } else { links.bs() };
        if L::UNIFORM_DISC && from < n {
            // one disc, every drone active: the drones through the window, as `hello` finds
            // them, then the BS
            self.reached_by(from, t, &p, links);
            for word in 0..self.width {
                let mut heard = self.mask[word];
                while heard != 0 {
                    let j = word * 64 + heard.trailing_zeros() as usize;
                    heard &= heard - 1;
                    if !self.lost(Kind::Hello, seq, from, from, j) {
                        learnt |= self.hold_hello(j, from, me, seq, air);
                    }
                }
            }
            if self.receives(from, at, n, seq, &p, links) {
                self.hold_hello(n, from, me, seq, air);
            }
            return learnt;
        }
        for j in 0..=n {
            if j == from || j < n && !links.active(j) || !self.receives(from, at, j, seq, &p, links) {
                continue;
            }
            learnt |= self.hold_hello(j, from, me, seq, air);
        }
        learnt
    }

    /// `j` (a drone, or the BS as `n`) holds hello `seq` of `from`, `me`; returns whether it
    /// newly learnt of the target from it (under `air.spread`).
    #[inline(always)]
    fn hold_hello<L>(&mut self, j: usize, from: usize, me: Heard, seq: u64, air: &mut Air<L>) -> bool {
        let n = self.n;
        self.hello[j * (n + 1) + from] = me;
        self.hseq[j * (n + 1) + from] = seq;
        let learns = j < n && air.spread && from < n && me.knows && !air.knows[j];
        if learns {
            air.knows[j] = true;
        }
        learns
    }

    /// The slot of hello `seq` of `j` in its ring (the low bits of its number).
    #[inline(always)]
    fn ring_slot(&self, j: usize, seq: u64) -> usize {
        j * self.ring_k + (seq as usize & (self.ring_k - 1))
    }

    /// Where, in `ring`, the hello of `j` that `i` (the BS: `n`) holds at `t` is, if it is
    /// still fresh: its sender's heard set at `base`, its MPRs at `base + wb`.
    #[inline]
    fn held(&self, i: usize, j: usize, t: f64) -> Option<usize> {
        if !self.fresh_hello(i, j, t) {
            return None;
        }
        let seq = self.hseq[i * (self.n + 1) + j];
        let slot = self.ring_slot(j, seq);
        // a fresh hello is among its sender's last `ring_k` (see `ring_slots`)
        debug_assert_eq!(self.ring_seq[slot], seq);
        (self.ring_seq[slot] == seq).then_some(slot * 2 * self.wb)
    }

    /// [`held`](Self::held) when the link is symmetric: the hello `i` holds of `j` lists `i`.
    #[inline]
    fn sym(&self, i: usize, j: usize, t: f64) -> Option<usize> {
        self.held(i, j, t)
            .filter(|&b| self.ring[b + i / 64] >> (i % 64) & 1 == 1)
    }

    /// Node `s` (a drone, or the BS as `n`) at `t`: into `sets[..wb]` the nodes it holds a
    /// hello of, into `sets[wb..2 wb]` its MPRs: RFC 3626's heuristic (8.3.1) over its
    /// symmetric neighbours N1 and the nodes N2 their hellos list (not in N1, not `s`): first
    /// every neighbour that alone reaches a node of N2, then, while a node of N2 is not
    /// reached, the neighbour that reaches most of those (the lowest index of a tie).
    fn choose_mprs(&mut self, s: usize, t: f64) {
        if self.wb == 1 {
            self.choose_mprs_word(s, t);
        } else {
            self.choose_mprs_words(s, t);
        }
    }

    /// [`choose_mprs`](Self::choose_mprs) for fewer than 64 drones: every set one word.
    fn choose_mprs_word(&mut self, s: usize, t: f64) {
        let n = self.n;
        let (mut heard, mut n1, mut once, mut twice) = (0u64, 0u64, 0u64, 0u64);
        let mut reach = [0u64; 64];
        for j in (0..=n).filter(|&j| j != s) {
            if !self.fresh_hello(s, j, t) {
                continue;
            }
            heard |= 1 << j;
            let seq = self.hseq[s * (n + 1) + j];
            let slot = self.ring_slot(j, seq);
            if self.ring_seq[slot] != seq {
                continue;
            }
            let r = self.ring[slot * 2];
            if r >> s & 1 == 1 {
                n1 |= 1 << j;
                reach[j] = r;
                twice |= once & r;
                once |= r;
            }
        }
        let two_hop = once & !n1 & !(1u64 << s);
        let alone = two_hop & !twice;
        let (mut mprs, mut left) = (0u64, two_hop);
        let mut rest = n1;
        while rest != 0 {
            let j = rest.trailing_zeros() as usize;
            rest &= rest - 1;
            if reach[j] & alone != 0 {
                mprs |= 1 << j;
                left &= !reach[j];
            }
        }
        while left != 0 {
            let (mut best, mut most) = (0usize, 0u32);
            let mut rest = n1 & !mprs;
            while rest != 0 {
                let j = rest.trailing_zeros() as usize;
                rest &= rest - 1;
                let k = (reach[j] & left).count_ones();
                if k > most {
                    (best, most) = (j, k);
                }
            }
            if most == 0 {
                break;
            }
            mprs |= 1 << best;
            left &= !reach[best];
        }
        self.sets[0] = heard;
        self.sets[1] = mprs;
    }

    /// [`choose_mprs`](Self::choose_mprs) for any number of drones (sets of `wb` words).
    fn choose_mprs_words(&mut self, s: usize, t: f64) {
        let (n, wb) = (self.n, self.wb);
        let (mut sets, mut n1) = (std::mem::take(&mut self.sets), std::mem::take(&mut self.n1));
        sets.iter_mut().for_each(|w| *w = 0);
        n1.clear();
        let (heard, rest) = sets.split_at_mut(wb);
        let (mprs, rest) = rest.split_at_mut(wb);
        let (once, rest) = rest.split_at_mut(wb);
        let (twice, rest) = rest.split_at_mut(wb);
        let (two_hop, left) = rest.split_at_mut(wb);
        for j in (0..=n).filter(|&j| j != s) {
            if self.fresh_hello(s, j, t) {
                heard[j / 64] |= 1 << (j % 64);
            }
        }
        // N1 (as `n1`: each neighbour's entry in `ring`) and the nodes it reaches
        for j in (0..=n).filter(|&j| j != s) {
            if let Some(b) = self.sym(s, j, t) {
                n1.push((j, b));
                for k in 0..wb {
                    twice[k] |= once[k] & self.ring[b + k];
                    once[k] |= self.ring[b + k];
                }
            }
        }
        // N2, and its nodes reached once; `once` becomes what no MPR reaches yet
        for (k, word) in two_hop.iter_mut().enumerate() {
            let mut skip = 0u64;
            for &(j, _) in n1.iter().filter(|&&(j, _)| j / 64 == k) {
                skip |= 1 << (j % 64);
            }
            if s / 64 == k {
                skip |= 1 << (s % 64);
            }
            *word = once[k] & !skip;
            twice[k] = *word & !twice[k];
        }
        left.copy_from_slice(two_hop);
        for &(j, b) in &n1 {
            if (0..wb).any(|k| self.ring[b + k] & twice[k] != 0) {
                mprs[j / 64] |= 1 << (j % 64);
                for (k, l) in left.iter_mut().enumerate() {
                    *l &= !self.ring[b + k];
                }
            }
        }
        while left.iter().any(|&l| l != 0) {
            let best = n1
                .iter()
                .filter(|&&(j, _)| mprs[j / 64] >> (j % 64) & 1 == 0)
                .map(|&(j, b)| {
                    let reach: u32 = (0..wb).map(|k| (self.ring[b + k] & left[k]).count_ones()).sum();
                    (reach, std::cmp::Reverse(j), b)
                })
                .max();
            let Some((reach, std::cmp::Reverse(j), b)) = best else {
                break;
            };
            if reach == 0 {
                break;
            }
            mprs[j / 64] |= 1 << (j % 64);
            for (k, l) in left.iter_mut().enumerate() {
                *l &= !self.ring[b + k];
            }
        }
        (self.sets, self.n1) = (sets, n1);
    }

    /// Drone `s`'s MPR selectors at `t` (its symmetric neighbours whose hello chose it) into
    /// `words` (drones, `width` words), and whether the BS is one; `None` when it has none.
    fn selectors(&mut self, s: usize, t: f64) -> Option<bool> {
        let n = self.n;
        let start = self.words.len();
        self.words.resize(start + self.width, 0);
        let mut any = false;
        let mut bs = false;
        for j in (0..=n).filter(|&j| j != s) {
            let chose = self
                .sym(s, j, t)
                .is_some_and(|b| self.ring[b + self.wb + s / 64] >> (s % 64) & 1 == 1);
            if !chose {
                continue;
            }
            any = true;
            if j == n {
                bs = true;
            } else {
                self.words[start + j / 64] |= 1 << (j % 64);
            }
        }
        if !any {
            self.words.truncate(start);
            return None;
        }
        Some(bs)
    }

    /// [`route`](Self::route) with `tc_senders = "mpr"`: over the symmetric links of `i`, the
    /// drones its neighbours' hellos list (two hops; a neighbour listing the BS links to it),
    /// and the selector lists of the topology messages it holds.
    fn route_mpr(&mut self, i: usize, t: f64) -> (i64, i64) {
        let (n, w) = (self.n, self.width);
        if self.sym(i, n, t).is_some() {
            return (BS_HOP, 1);
        }
        self.adj.clear();
        self.adj.resize(n * w, 0);
        self.bits.clear();
        self.bits.resize(w, 0);
        let mut ends = false;
        for j in (0..n).filter(|&j| j != i) {
            let Some(b) = self.sym(i, j, t) else {
                continue;
            };
            self.adj[i * w + j / 64] |= 1 << (j % 64);
            self.adj[j * w + i / 64] |= 1 << (i % 64);
            if self.ring[b + n / 64] >> (n % 64) & 1 == 1 {
                self.bits[j / 64] |= 1 << (j % 64);
                ends = true;
            }
            // the drones of the heard set (the BS's bit left out), one way: the search meets
            // `j` one hop from `i`, before any of them
            for word in 0..w {
                let drones = if word == n / 64 {
                    (1u64 << (n % 64)) - 1
                } else {
                    u64::MAX
                };
                self.adj[j * w + word] |= self.ring[b + word] & drones;
            }
        }
        ends |= self.add_topology(i, t);
        if !ends {
            return (NO_ROUTE, -1);
        }
        self.search(i)
    }

    /// Every drone's view at `t` (their tables and routes), into `views`.
    pub fn views(&mut self, t: f64, views: &mut Views) {
        let n = self.n;
        views.heard.resize(n, Vec::new());
        views.next_hop.resize(n, NO_ROUTE);
        views.hops.resize(n, -1);
        for i in 0..n {
            let mut table = std::mem::take(&mut views.heard[i]);
            self.heard(i, t, &mut table);
            views.heard[i] = table;
            let (nh, h) = self.route(i, t);
            views.next_hop[i] = nh;
            views.hops[i] = h;
        }
    }
}

/// How many of its last hellos a sender's ring keeps: more than it can send within a
/// `neighbor_hold_time` and two increments (a hello is sent at least `1 - jitter` of an
/// interval after the one before), and about no more than a mission holds; a power of two (a
/// hello's slot is the low bits of its number).
fn ring_slots(p: &NetworkConfig, mission_time: f64, time_step: f64) -> usize {
    let gap = p.hello_interval * (1.0 - p.jitter);
    let within = ((p.neighbor_hold_time + 2.0 * time_step) / gap).floor();
    let mission = (mission_time / gap).ceil();
    // (a ring too large for the machine is refused before the run, by the memory estimate)
    ((within.min(mission).clamp(0.0, 4_294_967_296.0) as usize) + 3).next_power_of_two()
}

#[inline]
fn d2(x0: f64, y0: f64, x1: f64, y1: f64) -> f64 {
    let (dx, dy) = (x1 - x0, y1 - y0);
    dx * dx + dy * dy
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::radio::Disc;

    fn cfg(n: usize) -> Config {
        let mut c = Config::paper("coverage", n);
        c.network.network = crate::config::NetworkModel::Protocol;
        c
    }

    fn state(id: usize, x: f64, y: f64, t: f64) -> Heard {
        Heard::new(id as u32, (x, y), 0.0, 0.0, t, false)
    }

    #[test]
    fn a_chain_learns_its_route_from_hellos_and_topology() {
        // BS at (2000, 2000); drones 900 m apart in a line away from it
        let c = cfg(3);
        let links = Disc::of(&c);
        let xs = [2900.0, 3800.0, 3950.0];
        let ys = [2000.0; 3];
        let mut m = Model::new(&c, 1, 0);
        let mut knows = [false; 3];
        let mut views = Views::empty(3);
        m.views(0.0, &mut views);
        assert_eq!(views.next_hop, [NO_ROUTE; 3]);
        for round in 0..2 {
            let t = 1.0 + round as f64;
            let mut air = Air {
                places: Places::still(&xs, &ys, &[0.0; 3]),
                links: &links,
                knows: &mut knows,
                spread: false,
            };
            m.hello(3, state(3, 0.0, 0.0, t), &mut air);
            for i in 0..3 {
                m.hello(i, state(i, xs[i], ys[i], t), &mut air);
            }
            for i in 0..3 {
                m.topology(i, state(i, xs[i], ys[i], t), &mut air);
            }
        }
        m.views(2.0, &mut views);
        assert_eq!(views.next_hop, [BS_HOP, 0, 1]);
        assert_eq!(views.hops, [1, 2, 3]);
        assert_eq!(views.heard[2].iter().map(|h| h.id).collect::<Vec<_>>(), [0, 1]);
        assert!(views.check(3).is_ok());
        // after the hold times, nothing is left
        m.views(2.0 + c.network.tc_hold_time + 0.1, &mut views);
        assert_eq!(views.next_hop, [NO_ROUTE; 3]);
        assert!(views.heard.iter().all(|h| h.is_empty()));
    }

    /// Drones still at `(xs, ys)`: `rounds` rounds at t = 1, 2, ...: a hello from the BS and
    /// from every drone in index order, then a topology message from every drone.
    fn rounds(m: &mut Model, c: &Config, xs: &[f64], ys: &[f64], rounds: usize) {
        let (n, links) = (xs.len(), Disc::of(c));
        let mut knows = vec![false; n];
        let zeros = vec![0.0; n];
        for round in 0..rounds {
            let t = 1.0 + round as f64;
            let mut air = Air {
                places: Places::still(xs, ys, &zeros),
                links: &links,
                knows: &mut knows,
                spread: false,
            };
            m.hello(n, state(n, 0.0, 0.0, t), &mut air);
            for i in 0..n {
                m.hello(i, state(i, xs[i], ys[i], t), &mut air);
            }
            for i in 0..n {
                m.topology(i, state(i, xs[i], ys[i], t), &mut air);
            }
        }
    }

    /// The senders of the topology messages `m` holds, and what each listed (its last).
    fn topology_lists(m: &Model) -> Vec<(u32, Vec<usize>, bool)> {
        let mut out: Vec<(u32, Vec<usize>, bool)> = Vec::new();
        for msg in &m.msgs {
            let list = (0..m.n)
                .filter(|&j| m.words[msg.start as usize + j / 64] >> (j % 64) & 1 == 1)
                .collect();
            out.retain(|(id, _, _)| *id != msg.state.id);
            out.push((msg.state.id, list, msg.bs));
        }
        out.sort();
        out
    }

    #[test]
    fn with_mprs_a_chain_learns_its_route_a_round_later_and_only_relays_send_topology() {
        // the chain of the test above: BS - 0 - 1 - 2 (1 and 2 150 m apart)
        let mut c = cfg(3);
        c.network.tc_senders = TcSenders::Mpr;
        let (xs, ys) = ([2900.0, 3800.0, 3950.0], [2000.0; 3]);
        let mut views = Views::empty(3);
        let mut m = Model::new(&c, 1, 0);
        rounds(&mut m, &c, &xs, &ys, 1);
        m.views(1.0, &mut views);
        // one hello each way: no link is known to be symmetric yet, no MPR chosen
        assert_eq!(views.next_hop, [NO_ROUTE; 3]);
        assert!(m.msgs.is_empty());
        let mut m = Model::new(&c, 1, 0);
        rounds(&mut m, &c, &xs, &ys, 2);
        m.views(2.0, &mut views);
        // 0 hears the BS both ways, 1 learns it from 0's hello (two hops); 2 chose 1 and 1
        // chose 0 as MPRs, but the BS chose none yet: no one tells 2 of a link to the BS
        assert_eq!(views.next_hop, [BS_HOP, 0, NO_ROUTE]);
        assert_eq!(views.hops, [1, 2, -1]);
        assert_eq!(topology_lists(&m), [(0, vec![1], false), (1, vec![2], false)]);
        let mut m = Model::new(&c, 1, 0);
        rounds(&mut m, &c, &xs, &ys, 3);
        m.views(3.0, &mut views);
        assert_eq!(views.next_hop, [BS_HOP, 0, 1]);
        assert_eq!(views.hops, [1, 2, 3]);
        // the BS chose 0 (its only way to 1), 0 chose 1 (its only way to 2); 2, chosen by
        // none, never sent one
        assert_eq!(topology_lists(&m), [(0, vec![1], true), (1, vec![0, 2], false)]);
        assert_eq!(views.heard[2].iter().map(|h| h.id).collect::<Vec<_>>(), [0, 1]);
        assert!(views.check(3).is_ok());
        // the same chain with every drone sending: the route after two rounds
        let c = cfg(3);
        let mut m = Model::new(&c, 1, 0);
        rounds(&mut m, &c, &xs, &ys, 2);
        m.views(2.0, &mut views);
        assert_eq!(views.next_hop, [BS_HOP, 0, 1]);
    }

    #[test]
    fn mprs_are_the_neighbours_that_alone_reach_a_two_hop_node_then_the_widest() {
        // far from the BS, r_c = 1000 m: s (0) with neighbours a (1), b (2), c (3), which reach
        // x (4: a only), y (5: a and b) and z (6: c only); a-b, a-c, b-c, x-y linked
        let pts = [
            (100.0, 100.0),
            (800.0, 100.0),
            (600.0, 600.0),
            (100.0, 800.0),
            (1500.0, 100.0),
            (1200.0, 900.0),
            (100.0, 1500.0),
        ];
        let (xs, ys): (Vec<f64>, Vec<f64>) = pts.iter().copied().unzip();
        let mut c = cfg(7);
        c.network.tc_senders = TcSenders::Mpr;
        let mut m = Model::new(&c, 1, 0);
        rounds(&mut m, &c, &xs, &ys, 3);
        // s chose a (alone to x) and c (alone to z), not b (y is a's already); y chose a over b
        // (a tie, the lower index); b chose c (alone to z) and then a (x, a tie with y).
        // So b, chosen by none, sends nothing; a and c list the neighbours that chose them.
        assert_eq!(
            topology_lists(&m),
            [(1, vec![0, 2, 3, 4, 5], false), (3, vec![0, 1, 2, 6], false)]
        );
    }

    #[test]
    fn the_mpr_choice_of_one_word_is_that_of_any_width() {
        // 40 drones scattered over a quarter of the area, some hellos lost: after a few rounds
        // every drone's (and the BS's) heard set and MPRs, both ways
        let mut c = cfg(40);
        c.network.tc_senders = TcSenders::Mpr;
        c.network.message_loss = 0.2;
        let mut draws = crate::rng::Rng::stream(5, 0, crate::rng::Purpose::Swarm);
        let xs: Vec<f64> = (0..40).map(|_| 1000.0 + 2500.0 * draws.uniform()).collect();
        let ys: Vec<f64> = (0..40).map(|_| 1000.0 + 2500.0 * draws.uniform()).collect();
        let mut m = Model::new(&c, 1, 0);
        rounds(&mut m, &c, &xs, &ys, 3);
        let mut chosen = 0;
        for s in 0..=40 {
            m.choose_mprs_word(s, 3.0);
            let one = m.sets[..2].to_vec();
            m.sets.iter_mut().for_each(|w| *w = u64::MAX);
            m.choose_mprs_words(s, 3.0);
            assert_eq!(one, m.sets[..2], "node {s}");
            chosen += one[1].count_ones();
        }
        assert!(chosen > 20, "{chosen} MPRs");
    }

    #[test]
    fn the_window_gives_every_link_a_test_at_the_instant_would() {
        // the paper's area, and one so large that positions round to a fraction of a micrometre
        // (a cluster about one range across), and 70 drones (two words a set) spread over eight
        // ranges, in several components
        window_against_every_pair(4000.0, 40, 1.2);
        window_against_every_pair(4e9, 40, 1.2);
        window_against_every_pair(4000.0, 70, 8.0);
    }

    /// Drones at top speed, turning at random, many of them near the range of each other, in
    /// the middle of an area of side `side`: the links a hello finds through the window are
    /// those of a test of every pair then, and a lossless flood reaches the drones a search
    /// over every pair's test reaches.
    fn window_against_every_pair(side: f64, n: usize, across: f64) {
        let mut c = cfg(n);
        c.world.area_side = side;
        c.team.drone_speeds = Some((0..n).map(|i| 1.0 + (i % 7) as f64 * 3.0).collect());
        let links = Disc::of(&c);
        let r = c.links.comm_range;
        let mut m = Model::new(&c, 1, 0);
        let mut draws = crate::rng::Rng::stream(3, 0, crate::rng::Purpose::Swarm);
        let mut uniform = move || draws.uniform();
        // a cluster `across` ranges across, so that many pairs sit near the range
        let mut xs: Vec<f64> = (0..n).map(|_| side / 2.0 + across * r * uniform()).collect();
        let mut ys: Vec<f64> = (0..n).map(|_| side / 2.0 + across * r * uniform()).collect();
        let (mut t, mut near, mut windows, mut parts) = (0.0, 0, 0, 0);
        for _ in 0..400 {
            let dt = 0.3 * uniform();
            for i in 0..n {
                let (s, c) = crate::math::sin_cos(2.0 * std::f64::consts::PI * uniform());
                let v = m.vmax[i] * uniform().max(0.5);
                xs[i] += v * dt * c;
                ys[i] += v * dt * s;
            }
            t += dt;
            let start = m.window.start;
            let from = (uniform() * n as f64) as usize;
            let zeros = vec![0.0; n];
            let places = Places::still(&xs, &ys, &zeros);
            m.reached_by(from, t, &places, &links);
            windows += (m.window.start != start) as usize;
            for j in 0..n {
                let d2 = d2(xs[from], ys[from], xs[j], ys[j]);
                let linked = j != from && links.link(from, j, d2);
                assert_eq!(m.mask[j / 64] >> (j % 64) & 1 == 1, linked, "{from} -> {j} at {t}");
                near += ((d2.sqrt() - r).abs() < 1.0) as usize;
            }
            // a lossless flood's receivers (its sender among them): the component, against a
            // search testing every pair
            m.component(from, &places, &links);
            let mut reached = vec![false; n];
            let mut queue = vec![from];
            reached[from] = true;
            while let Some(u) = queue.pop() {
                for v in 0..n {
                    if !reached[v] && links.link(u, v, d2(xs[u], ys[u], xs[v], ys[v])) {
                        reached[v] = true;
                        queue.push(v);
                    }
                }
            }
            for (j, &got) in reached.iter().enumerate() {
                assert_eq!(
                    m.bits[j / 64] >> (j % 64) & 1 == 1,
                    got,
                    "flood from {from} reaching {j} at {t}"
                );
            }
            parts += reached.contains(&false) as usize;
        }
        assert!(windows > 10, "{windows} windows");
        assert!(near > 0, "no pair came within 1 m of the range");
        if across > 2.0 {
            assert!(parts > 100, "only {parts} floods of 400 left a drone out");
        }
    }

    #[test]
    fn every_reception_is_lost_with_a_loss_of_one() {
        let mut c = cfg(3);
        c.network.message_loss = 1.0;
        let links = Disc::of(&c);
        let (xs, ys) = ([2000.0, 2100.0, 2200.0], [2000.0; 3]);
        let mut m = Model::new(&c, 1, 0);
        let mut knows = [true, false, false];
        for i in 0..3 {
            let mut s = state(i, xs[i], ys[i], 1.0);
            s.knows = knows[i];
            let mut air = Air {
                places: Places::still(&xs, &ys, &[0.0; 3]),
                links: &links,
                knows: &mut knows,
                spread: true,
            };
            m.hello(i, s, &mut air);
            m.topology(i, s, &mut air);
        }
        let mut views = Views::empty(3);
        m.views(1.0, &mut views);
        assert!(views.heard.iter().all(|h| h.is_empty()));
        assert_eq!(knows, [true, false, false]);
    }

    #[test]
    fn views_from_outside_are_checked() {
        let mut v = Views::empty(2);
        assert!(v.check(2).is_ok());
        assert!(v.check(3).unwrap_err().contains("for 3 drones"));
        v.next_hop[0] = 0;
        assert!(v.check(2).unwrap_err().starts_with("next_hop"));
        v.next_hop[0] = BS_HOP;
        assert!(v.check(2).unwrap_err().starts_with("hops"));
        v.hops[0] = 1;
        v.heard[1].push(state(1, 0.0, 0.0, 0.0));
        assert!(v.check(2).unwrap_err().starts_with("neighbours"));
    }
}
