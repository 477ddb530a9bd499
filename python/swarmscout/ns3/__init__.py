"""Network simulators: the mobility export ([`mobility`][swarmscout.ns3.mobility]), the ns-3 replay of
runs ([`replay`][swarmscout.ns3.replay]) and missions in closed loop with ns-3
([`closed_loop`][swarmscout.ns3.closed_loop]).
"""
