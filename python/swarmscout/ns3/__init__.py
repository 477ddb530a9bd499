"""Network simulators: the mobility export ([`mobility`][swarmscout.ns3.mobility]) and the ns-3 replay of
runs ([`replay`][swarmscout.ns3.replay]).
"""
