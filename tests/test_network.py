"""The protocol network (``network = "protocol"``): deterministic, refused out of bounds, the
planners acting alone when every message is lost, near the ideal network when messages are
frequent, and the views a caller gives from outside."""

from __future__ import annotations

import hashlib
import math

import numpy as np
import pandas as pd
import pytest

from swarmscout import Mission, Scenario, ScenarioError, make_scenario, simulate
from swarmscout.cli import main


def protocol(**kw):
    kw.setdefault("drones", 8)
    kw.setdefault("mission_time", 900.0)
    return Scenario(network="protocol", **kw)


@pytest.mark.parametrize("planner", ["coverage", "connectivity", "detect_then_deliver"])
def test_identical_for_one_or_two_threads_and_for_any_stepping(planner):
    sc = protocol(planner=planner, message_loss=0.1, dead_reckoning=True, info="component")
    one = simulate(sc, runs=16, seed=11, threads=1)
    two = simulate(sc, runs=16, seed=11, threads=2)
    pd.testing.assert_frame_equal(one, two)
    assert one.t_notify.notna().any()
    for run in (0, 5):
        m = Mission(sc, seed=11, run=run)
        while not m.done:
            m.step(increments=7)
        pd.testing.assert_frame_equal(m.record().reset_index(drop=True), one.iloc[[run]].reset_index(drop=True))


def test_with_every_message_lost_a_drone_plans_alone_and_never_notifies():
    # the coverage planner without a neighbour flies straight on, as random_direction does
    lost = simulate(protocol(planner="coverage", message_loss=1.0, mission_time=1200), runs=40, seed=3)
    alone = simulate(Scenario(planner="random_direction", drones=8, mission_time=1200), runs=40, seed=3)
    np.testing.assert_array_equal(lost.t_detect.to_numpy(), alone.t_detect.to_numpy())
    assert lost.t_detect.notna().sum() > 10
    assert lost.t_notify.isna().all()
    m = Mission(protocol(message_loss=1.0), seed=3)
    for _ in range(10):
        m.step()
    v = m.views()
    assert all(len(t) == 0 for t in v.neighbours) and (v.next_hop == -1).all()


def test_frequent_messages_approach_the_ideal_network():
    # hellos and topology every 0.1 s, held 0.3 s, no delay, a retry every increment: the
    # views are at most 0.3 s old, so p_notify and the (censored) notification time agree with
    # the ideal network's within their sampling error (4 standard errors of the difference)
    base = dict(planner="coverage", drones=8, mission_time=1500.0)
    fast = dict(network="protocol", hello_interval=0.1, neighbor_hold_time=0.3, tc_interval=0.1,
                tc_hold_time=0.3, per_hop_delay=0.0, notify_retry_interval=0.1, jitter=0.0)
    runs = 300
    ideal = simulate(Scenario(**base), runs=runs, seed=21)
    prot = simulate(Scenario(**base, **fast), runs=runs, seed=21)
    for name, a, b in [
        ("p_notify", ideal.t_notify.notna(), prot.t_notify.notna()),
        ("t_notify", ideal.t_notify.fillna(1500.0), prot.t_notify.fillna(1500.0)),
    ]:
        se = math.sqrt(a.var() / runs + b.var() / runs)
        assert abs(a.mean() - b.mean()) <= 4 * se + 1e-12, f"{name}: {a.mean()} vs {b.mean()} (se {se})"
    # and slow, lossy messages are measurably worse: the check above can fail
    slow = simulate(Scenario(**base, network="protocol", hello_interval=5.0, message_loss=0.3), runs=runs, seed=21)
    assert slow.t_notify.fillna(1500.0).mean() > ideal.t_notify.fillna(1500.0).mean()


@pytest.mark.parametrize(
    ("fields", "named"),
    [
        ({"network": "protocol", "message_loss": 1.5}, "message_loss"),
        ({"network": "protocol", "hello_interval": 0.0}, "hello_interval"),
        ({"network": "protocol", "jitter": 0.9}, "jitter"),
        ({"network": "protocol", "tc_hold_time": -1.0}, "tc_hold_time"),
        ({"hello_interval": 1.0}, "hello_interval"),
        ({"network": "protocol", "false_alarm_rate": 0.01}, "false_alarm_rate"),
        ({"network": "protocol", "planner": "static"}, "network"),
        ({"network": "oracle"}, "network"),
        ({"network": "protocol", "tc_senders": "olsr"}, "tc_senders"),
        ({"tc_senders": "mpr"}, "tc_senders"),
    ],
)
def test_out_of_bounds_fields_are_refused_naming_them(fields, named):
    with pytest.raises(ScenarioError) as e:
        simulate(make_scenario({"drones": 4, **fields}), runs=1)
    assert e.value.field == named, str(e.value)


def test_the_cli_exits_2_naming_the_field(capsys):
    code = main(["run", "--set", "hello_interval=1", "--runs", "2", "--quiet"])
    out, err = capsys.readouterr()
    assert code == 2, out + err
    assert "hello_interval" in err and "network = `protocol`" in err and "Traceback" not in out + err
    # a choice is shown as it is written, not as a quoted string
    code = main(["run", "--set", "tc_senders=mpr", "--runs", "2", "--quiet"])
    out, err = capsys.readouterr()
    assert code == 2, out + err
    assert "tc_senders: `mpr` is used only by the protocol network" in err and "Traceback" not in out + err


def test_external_views_drive_the_planners_and_the_notification():
    sc = protocol(drones=3, mission_time=600.0)
    m = Mission(sc, seed=2, network_views="external")
    assert m.next_decision_time() == 2.0
    launch = m.observe().headings
    np.testing.assert_array_equal(m.planned_headings(), launch)  # nobody heard: nobody turns
    m.step()
    # drone 0 hears drone 1 right beside it, to its east: the coverage planner turns it west
    x, y = m.observe().positions[0]
    m.set_views(neighbours=[[(1, x + 1.0, y, 0.0, 5.0, m.time, False)], [], []], next_hop=[-2, -1, -1],
                hops=[1, -1, -1])
    v = m.views()
    assert v.neighbours[0].shape == (1, 7) and v.next_hop.tolist() == [-2, -1, -1]
    assert math.cos(m.planned_headings()[0]) < -0.999
    with pytest.raises(ScenarioError, match="already made"):
        m.set_views(neighbours=[[], [], []], next_hop=[-1] * 3, hops=[-1] * 3)
    m.step()
    with pytest.raises(ScenarioError, match="next_hop"):
        m.set_views(neighbours=[[], [], []], next_hop=[0, -1, -1], hops=[-1] * 3)
    with pytest.raises(ScenarioError, match="detected"):
        m.deliver_notification(m.time, 1)
    # the engine never notifies by itself: only a delivery from outside does
    for run in range(40):
        m = Mission(protocol(drones=3, mission_time=2500.0), seed=2, run=run, network_views="external")
        while not m.observe().detected and not m.done:
            m.step()
        if m.observe().detected:
            break
    assert m.observe().detected and not m.observe().notified
    m.step()
    assert not m.observe().notified
    m.learn([True, True, True])
    assert m.observe().knows.all()
    m.deliver_notification(m.time, 2)
    rec = m.record().iloc[0]
    assert m.done and rec.hops == 2 and rec.t_notify == pytest.approx(m.time - m.observe().target_start)


def test_external_views_need_the_protocol_network():
    with pytest.raises(ScenarioError, match="network = `protocol`"):
        Mission(Scenario(drones=3), network_views="external")
    with pytest.raises(ScenarioError, match="network_views"):
        Mission(protocol(), network_views="ns3")
    with pytest.raises(ScenarioError, match="ideal"):
        Mission(Scenario(drones=3)).views()


#: protocol records pinned when the model's links, schedule and pictures were made cheaper: a
#: disc graph at the paper's density, every planner, loss with dead reckoning, component
#: knowledge, drones of different and redrawn speeds (the link windows' margins), the general
#: radio; any change to them is a change of the model, not a refactor
PINNED = {
    "coverage_26": (dict(planner="coverage", drones=26, mission_time=900.0), "c4530abe259d55a5"),
    "connectivity_15": (dict(planner="connectivity", drones=15), "01fd9704a136f272"),
    "dtd_loss_dr": (dict(planner="detect_then_deliver", drones=10, message_loss=0.2, dead_reckoning=True),
                    "987269f187f35276"),
    "hybrid_component_500": (dict(planner="hybrid", drones=10, info="component", comm_range=500.0, bs_range=500.0),
                             "53a363916c146fab"),
    "speeds_disc": (dict(planner="coverage", drones=12, drone_speeds=[1.0, 9.0] * 6,
                         speed_model="uniform_per_decision", mission_time=1200.0), "5ba2c413fed6aac6"),
    "speeds_log_distance": (dict(planner="connectivity", drones=8, drone_speeds=[3.0, 5.0, 7.0, 5.0, 2.0, 6.0, 5.0, 4.0],
                                 radio="log_distance", shadowing_sigma_db=4.0, mission_time=1200.0),
                            "f5d87b31a3974386"),
    # OLSR's relays (the same records since their first version, through two cheaper ones)
    "mpr_connectivity_15": (dict(planner="connectivity", drones=15, tc_senders="mpr"), "f0c137f74ee62640"),
    "mpr_coverage_26_loss": (dict(planner="coverage", drones=26, mission_time=900.0, tc_senders="mpr",
                                  message_loss=0.1), "ff4693b777b1b136"),
}


@pytest.mark.parametrize("name", sorted(PINNED))
def test_protocol_records_are_those_pinned(name):
    kw, digest = PINNED[name]
    df = simulate(Scenario(network="protocol", **kw), runs=40, seed=21, threads=1)
    assert df.t_detect.notna().any()
    assert hashlib.sha256(df.to_csv(float_format="%.17g").encode()).hexdigest()[:16] == digest


# ---------------------------------------------------------------- tc_senders = "mpr"

MPR_CASES = {
    "connectivity_loss": dict(planner="connectivity", drones=12, message_loss=0.1, dead_reckoning=True, info="component"),
    "coverage_log_distance_joins": dict(planner="coverage", drones=8, radio="log_distance", shadowing_sigma_db=3.0,
                                        drone_join_times=[0.0] * 6 + [100.0, 100.0], battery_time=700.0),
}


@pytest.mark.parametrize("name", sorted(MPR_CASES))
def test_with_mprs_identical_for_one_or_two_threads_and_for_any_stepping(name):
    sc = protocol(tc_senders="mpr", **MPR_CASES[name])
    one = simulate(sc, runs=16, seed=11, threads=1)
    two = simulate(sc, runs=16, seed=11, threads=2)
    pd.testing.assert_frame_equal(one, two)
    assert one.t_notify.notna().any()
    # a model of its own: not the records of every drone sending topology messages
    assert not one.equals(simulate(protocol(**MPR_CASES[name]), runs=16, seed=11))
    for run in (0, 5):
        m = Mission(sc, seed=11, run=run)
        while not m.done:
            m.step(increments=7)
        pd.testing.assert_frame_equal(m.record().reset_index(drop=True), one.iloc[[run]].reset_index(drop=True))


def _known_and_routes(tc_senders: str, until: float) -> tuple[float, float]:
    """The mean number of drones a drone knows, and the share of drones with a route, over
    the decisions of runs 0-3 from 100 s to ``until`` (26 drones, r_c = 1000 m, coverage)."""
    known, routes = [], []
    for run in range(4):
        m = Mission(Scenario(network="protocol", tc_senders=tc_senders, drones=26, planner="coverage",
                             mission_time=until), seed=5, run=run, until_end=True)
        while not m.done:
            m.step(increments=20)
            if m.time >= 100.0:
                v = m.views()
                known += [len(t) for t in v.neighbours]
                routes += list(v.next_hop != -1)
    return float(np.mean(known)), float(np.mean(routes))


def test_with_mprs_a_spread_team_knows_fewer_drones_and_still_has_routes():
    # as OLSR: only relays send topology messages, so a drone of a team spread over several
    # ranges knows its neighbours and the relays, not every drone; the routes remain
    known_all, routes_all = _known_and_routes("all", 300.0)
    known_mpr, routes_mpr = _known_and_routes("mpr", 300.0)
    assert known_all > 20.0
    assert known_mpr < 0.8 * known_all
    assert routes_all > 0.4
    assert routes_mpr > 0.8 * routes_all
