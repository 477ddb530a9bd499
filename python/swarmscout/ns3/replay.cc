// swarmscout-replay: one mission's mobility (an ns-2 trace) replayed in ns-3, with 802.11 ad hoc
// radios, a routing protocol, and UDP notifications from the drones that know of the target to
// the base station (the trace's last node). Built by swarmscout.ns3.build against the headers
// and libraries of the `ns3` wheel; driven by swarmscout.ns3.replay, which writes its inputs.
//
// Three modes:
//   --sample=FILE   read times (s, one a line) and print every node's position at each of them
//                   ("t node x y z" lines) after the trace is installed; nothing else runs.
//   --pipe          closed loop: no trace; the motion, the senders and the simulated time come
//                   as commands on stdin, one a line, and every answer is one JSON line on stdout
//                   (the protocol below; swarmscout.ns3.closed_loop drives it).
//   otherwise       replay the run and print one JSON object with what happened.
//
// Pipe protocol, version 1. On start the program prints
//   {"protocol": "swarmscout-replay-pipe", "version": 1, "nodes": N}
// then reads commands (times are absolute simulation times in s, never before the present):
//   move T I X Y VX VY   at T node I is at (X, Y) (z: --altitude for drones, 0 for the base
//                        station) and moves at (VX, VY) m/s (ConstantVelocityMobilityModel)
//   send T I             from T drone I sends the notification every --interval s until the
//                        base station has one (the UDP packets of the replay)
//   run T                simulate up to T; answer {"t", "delivered", "time", "from", "seq",
//                        "hops", "sent", "received"}: the first reception at the base station,
//                        if any (its sender, which of the sender's packets it was, from 0)
//   tables               answer {"t", "nodes": [{"neighbors": [J, ...], "routes": [[DEST, NEXT,
//                        HOPS], ...]}, ...]}: every node's neighbour set and routing table now
//                        (OLSR: its symmetric neighbours and routing table; AODV: the valid
//                        entries of its routing table, neighbours being the 1-hop ones), and
//                        "heard": [[J, T], ...], the drones it holds a message of (OLSR: its
//                        neighbours and the originators of its topology set; AODV: its
//                        neighbours) with T the first reception of J's latest message (OLSR;
//                        AODV: now)
//   quit                 write the optional outputs and exit 0 (as does the end of stdin)
// A malformed command ends the program with exit 2 and a message on stderr.
//
// Senders file: one line "node start_time" per sending drone (times in trace time, s). Each
// sender sends a notification at its start time and then, with --retry=interval, every
// --interval s until the base station has one or --stop is reached (--retry=once: one packet;
// --retry=backoff: the interval doubles after each packet, up to 64 times --interval).
//
// Outputs for network researchers' tools (each optional): --pcap=DIR (one PCAP file of the
// Wi-Fi frames per node, DIR/node-I.pcap, radiotap headers), --ascii=FILE (ns-3's ASCII trace of
// the Wi-Fi PHYs), --flowmon=FILE (FlowMonitor's XML statistics, flows of every IPv4 packet) and
// --netanim=FILE (NetAnim's XML animation: every node, its position updates and the packets).
//
// Geometry: drones fly at the trace's z (the scenario's altitude), the base station stands on
// the ground (z = 0); see TwoRangePropagationLossModel for the disc channel's test.

#include "ns3/aodv-module.h"
#include "ns3/core-module.h"
#include "ns3/dsdv-module.h"
#include "ns3/flow-monitor-module.h"
#include "ns3/internet-module.h"
#include "ns3/mobility-module.h"
#include "ns3/network-module.h"
#include "ns3/olsr-module.h"
#include "ns3/propagation-module.h"
#include "ns3/wifi-module.h"
#ifdef SWARMSCOUT_NETANIM
// NetAnim's module links LTE, WiMAX, UAN and more, which make every start half as long again:
// it is compiled in only in the program --netanim runs (swarmscout.ns3.build)
#include "ns3/netanim-module.h"
#endif

#include <csignal>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <map>
#include <unistd.h>
#ifdef __linux__
#include <sys/prctl.h>
#endif
#include <memory>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

using namespace ns3;

namespace
{

// The disc channel with two ranges: drone-drone links reach the drone range, links with the
// base station (one given mobility model) the BS range; within range the signal arrives at the
// transmit power, beyond it at -1000 dBm (as RangePropagationLossModel does for one range).
// The test is the engine's: drones share one altitude, so their 3-D distance is the planar one;
// a drone at altitude h reaches the grounded base station within the 3-D range r_bs exactly when
// its planar distance is within the ground footprint sqrt(r_bs^2 - h^2), which the engine tests
// (squared planar distance within the squared footprint, computed as the engine computes it).
class TwoRangePropagationLossModel : public PropagationLossModel
{
  public:
    static TypeId GetTypeId()
    {
        static TypeId tid = TypeId("swarmscout::TwoRangePropagationLossModel")
                                .SetParent<PropagationLossModel>()
                                .AddConstructor<TwoRangePropagationLossModel>();
        return tid;
    }

    void Configure(double droneRange, double bsRange, double altitude, Ptr<MobilityModel> bs)
    {
        m_drone = droneRange;
        m_bs = altitude == 0 ? bsRange : std::sqrt(std::max(bsRange * bsRange - altitude * altitude, 0.0));
        m_bsModel = bs;
    }

  private:
    double DoCalcRxPower(double txPowerDbm, Ptr<MobilityModel> a, Ptr<MobilityModel> b) const override
    {
        double range = (a == m_bsModel || b == m_bsModel) ? m_bs : m_drone;
        // the engine's test: squared planar distance within the squared range (or footprint)
        Vector pa = a->GetPosition();
        Vector pb = b->GetPosition();
        double dx = pa.x - pb.x;
        double dy = pa.y - pb.y;
        return dx * dx + dy * dy <= range * range ? txPowerDbm : -1000.0;
    }

    int64_t DoAssignStreams(int64_t) override
    {
        return 0;
    }

    double m_drone{0};
    double m_bs{0};
    Ptr<MobilityModel> m_bsModel;
};

struct Outcome
{
    bool delivered{false};
    double time{NAN};
    int hops{-1};
    int from{-1};
    int seq{-1};
    uint64_t sent{0};
    uint64_t received{0};
};

Outcome g_out;
bool g_pipe = false;
const uint16_t kPort = 9;
const uint8_t kTtl = 64;

void
Receive(Ptr<Socket> socket)
{
    Address from;
    while (Ptr<Packet> p = socket->RecvFrom(from))
    {
        g_out.received++;
        if (g_out.delivered)
        {
            continue;
        }
        SocketIpTtlTag ttl;
        uint8_t buf[8] = {0};
        p->CopyData(buf, sizeof(buf));
        uint32_t sender = 0;
        std::memcpy(&sender, buf, sizeof(sender));
        uint32_t seq = 0;
        std::memcpy(&seq, buf + 4, sizeof(seq));
        g_out.seq = static_cast<int>(seq);
        g_out.delivered = true;
        g_out.time = Simulator::Now().GetSeconds();
        g_out.from = static_cast<int>(sender);
        // every router on the way decremented the TTL once; links = routers + 1
        g_out.hops = p->PeekPacketTag(ttl) ? static_cast<int>(kTtl) - static_cast<int>(ttl.GetTtl()) + 1 : -1;
        if (!g_pipe)
        {
            Simulator::Stop();
        }
    }
}

struct Sender
{
    Ptr<Socket> socket;
    uint32_t node{0};
    uint32_t seq{0};
    double interval{2.0};
};

std::string g_retry = "interval";
double g_stop = 0;
double g_maxInterval = 0;

void
Send(std::shared_ptr<Sender> s)
{
    if (g_out.delivered)
    {
        return;
    }
    uint8_t buf[32] = {0};
    std::memcpy(buf, &s->node, sizeof(s->node));
    std::memcpy(buf + 4, &s->seq, sizeof(s->seq));
    s->socket->Send(Create<Packet>(buf, sizeof(buf)));
    g_out.sent++;
    s->seq++;
    if (g_retry == "once")
    {
        return;
    }
    double next = s->interval;
    if (g_retry == "backoff")
    {
        s->interval = std::min(2.0 * s->interval, g_maxInterval);
    }
    if (Simulator::Now().GetSeconds() + next < g_stop)
    {
        Simulator::Schedule(Seconds(next), &Send, s);
    }
}

// Drone `id` (node `node`) as a sender of notifications to the base station's address.
std::shared_ptr<Sender>
MakeSender(Ptr<Node> node, uint32_t id, double interval, Ipv4Address bs)
{
    auto s = std::make_shared<Sender>();
    s->node = id;
    s->interval = interval;
    s->socket = Socket::CreateSocket(node, UdpSocketFactory::GetTypeId());
    s->socket->SetIpTtl(kTtl);
    s->socket->Connect(InetSocketAddress(bs, kPort));
    return s;
}

void
Sample(NodeContainer nodes)
{
    double t = Simulator::Now().GetSeconds();
    for (uint32_t i = 0; i < nodes.GetN(); ++i)
    {
        Vector p = nodes.Get(i)->GetObject<MobilityModel>()->GetPosition();
        std::cout << std::setprecision(17) << t << " " << i << " " << p.x << " " << p.y << " " << p.z << "\n";
    }
}

int
Fail(const std::string& what)
{
    std::cerr << "swarmscout-replay: " << what << std::endl;
    return 2;
}

std::string
Num(double v)
{
    std::ostringstream o;
    o << std::setprecision(17) << v;
    return o.str();
}

// OLSR's receptions: for each node, each originator's latest message (sequence number) and
// when it first arrived (a forwarded copy of a message heard already does not make it newer)
std::vector<std::map<uint32_t, std::pair<uint16_t, double>>> g_heard;

void
OlsrRx(uint32_t node, const olsr::PacketHeader&, const olsr::MessageList& messages)
{
    for (const auto& m : messages)
    {
        auto& h = g_heard[node];
        uint32_t from = m.GetOriginatorAddress().Get();
        auto it = h.find(from);
        if (it == h.end() || it->second.first != m.GetMessageSequenceNumber())
        {
            h[from] = {m.GetMessageSequenceNumber(), Simulator::Now().GetSeconds()};
        }
    }
}

void
Move(Ptr<ConstantVelocityMobilityModel> m, Vector p, Vector v)
{
    m->SetPosition(p);
    m->SetVelocity(v);
}

// Every node's neighbour set and routing table now, as the "tables" answer's "nodes" list;
// addresses are mapped to node indices (entries for other addresses, e.g. broadcast, are left out).
std::string
Tables(NodeContainer nodes, const std::map<uint32_t, int>& index, const std::string& routing)
{
    std::ostringstream o;
    o << "[";
    for (uint32_t i = 0; i < nodes.GetN(); ++i)
    {
        std::vector<int> nb;
        std::vector<std::array<int, 3>> routes;
        std::map<int, double> heard;
        auto node = [&](Ipv4Address a) {
            auto it = index.find(a.Get());
            return it == index.end() ? -1 : it->second;
        };
        Ptr<Ipv4RoutingProtocol> proto = nodes.Get(i)->GetObject<Ipv4>()->GetRoutingProtocol();
        if (routing == "olsr")
        {
            Ptr<olsr::RoutingProtocol> olsr = DynamicCast<olsr::RoutingProtocol>(proto);
            for (const auto& t : olsr->GetNeighbors())
            {
                int j = node(t.neighborMainAddr);
                if (t.status == olsr::NeighborTuple::STATUS_SYM && j >= 0)
                {
                    nb.push_back(j);
                }
            }
            std::vector<Ipv4Address> known;
            for (const auto& t : olsr->GetNeighbors())
            {
                known.push_back(t.neighborMainAddr);
            }
            for (const auto& t : olsr->GetTopologySet())
            {
                known.push_back(t.lastAddr);
            }
            for (Ipv4Address a : known)
            {
                int j = node(a);
                auto it = g_heard[i].find(a.Get());
                if (j >= 0 && j != static_cast<int>(i) && it != g_heard[i].end())
                {
                    heard[j] = it->second.second;
                }
            }
            for (const auto& e : olsr->GetRoutingTableEntries())
            {
                int d = node(e.destAddr);
                int n = node(e.nextAddr);
                if (d >= 0 && n >= 0)
                {
                    routes.push_back({d, n, static_cast<int>(e.distance)});
                }
            }
        }
        else
        {
            // AODV keeps its table private: read it back from its printout
            // (Destination Gateway Interface Flag Expire Hops)
            std::ostringstream table;
            proto->PrintRoutingTable(Create<OutputStreamWrapper>(&table), Time::S);
            std::istringstream lines(table.str());
            std::string line;
            while (std::getline(lines, line))
            {
                std::istringstream f(line);
                std::string dest, gw, iface, flag, expire;
                int hops = -1;
                if (!(f >> dest >> gw >> iface >> flag >> expire >> hops) || flag != "UP")
                {
                    continue;
                }
                int d = node(Ipv4Address(dest.c_str()));
                int n = node(Ipv4Address(gw.c_str()));
                if (d >= 0 && n >= 0 && d != static_cast<int>(i))
                {
                    routes.push_back({d, n, hops});
                    if (hops == 1)
                    {
                        nb.push_back(d);
                        heard[d] = Simulator::Now().GetSeconds();
                    }
                }
            }
        }
        std::sort(nb.begin(), nb.end());
        std::sort(routes.begin(), routes.end());
        o << (i ? ", " : "") << "{\"neighbors\": [";
        for (size_t k = 0; k < nb.size(); ++k)
        {
            o << (k ? ", " : "") << nb[k];
        }
        o << "], \"routes\": [";
        for (size_t k = 0; k < routes.size(); ++k)
        {
            o << (k ? ", " : "") << "[" << routes[k][0] << ", " << routes[k][1] << ", " << routes[k][2] << "]";
        }
        o << "], \"heard\": [";
        bool first = true;
        for (const auto& [j, t] : heard)
        {
            o << (first ? "" : ", ") << "[" << j << ", " << Num(t) << "]";
            first = false;
        }
        o << "]}";
    }
    o << "]";
    return o.str();
}

std::string
Delivery()
{
    std::ostringstream o;
    o << "\"delivered\": " << (g_out.delivered ? "true" : "false")
      << ", \"time\": " << (g_out.delivered ? Num(g_out.time) : std::string("null")) << ", \"hops\": " << g_out.hops
      << ", \"from\": " << g_out.from;
    if (g_pipe) // which of the sender's packets arrived (the replay's answer keeps its fields)
    {
        o << ", \"seq\": " << g_out.seq;
    }
    o << ", \"sent\": " << g_out.sent << ", \"received\": " << g_out.received;
    return o.str();
}

} // namespace

int
main(int argc, char* argv[])
{
    std::string trace;
    std::string senders;
    std::string sample;
    std::string routing = "olsr";
    std::string standard = "80211a";
    std::string channel = "disc";
    std::string pcap;
    std::string ascii;
    std::string flowmon;
    std::string netanim;
    double altitude = 0;
    uint32_t nodesN = 0;
    double rc = 1000;
    double rbs = 1000;
    double interval = 2.0;
    double exponent = 3.0;
    uint32_t seed = 1;
    uint64_t run = 1;
    bool pipe = false;
    CommandLine cmd;
    cmd.AddValue("trace", "ns-2 mobility trace", trace);
    cmd.AddValue("nodes", "nodes in the trace (drones + the base station, the last)", nodesN);
    cmd.AddValue("senders", "file of `node start_time` lines", senders);
    cmd.AddValue("sample", "file of times: print positions and exit", sample);
    cmd.AddValue("routing", "olsr|aodv|dsdv", routing);
    cmd.AddValue("standard", "80211a|80211b|80211g|80211n", standard);
    cmd.AddValue("channel", "disc|log-distance", channel);
    cmd.AddValue("rc", "drone-drone range (m)", rc);
    cmd.AddValue("rbs", "drone-base station range (m, 3-D: the base station is on the ground)", rbs);
    cmd.AddValue("altitude", "the drones' altitude (m; the trace's z)", altitude);
    cmd.AddValue("pcap", "folder: one PCAP file per node (node-I.pcap)", pcap);
    cmd.AddValue("ascii", "file: ns-3's ASCII trace of the Wi-Fi PHYs", ascii);
    cmd.AddValue("flowmon", "file: FlowMonitor's XML statistics", flowmon);
    cmd.AddValue("netanim", "file: NetAnim's XML animation", netanim);
    cmd.AddValue("exponent", "log-distance path loss exponent", exponent);
    cmd.AddValue("interval", "retry interval (s)", interval);
    cmd.AddValue("retry", "interval|once|backoff", g_retry);
    cmd.AddValue("stop", "simulation end (s)", g_stop);
    cmd.AddValue("seed", "ns-3 RngSeed", seed);
    cmd.AddValue("rngrun", "ns-3 RngRun", run);
    cmd.AddValue("pipe", "closed loop: commands on stdin, answers on stdout (see the source)", pipe);
    cmd.Parse(argc, argv);
    g_pipe = pipe;
    if ((trace.empty() && !pipe) || nodesN < 2)
    {
        return Fail("--nodes (>= 2) and --trace (or --pipe) are required");
    }
    if (pipe)
    {
#ifdef __linux__
        // the driver's death (even SIGKILL) ends this program too: no process is left behind
        pid_t parent = getppid();
        prctl(PR_SET_PDEATHSIG, SIGTERM);
        if (getppid() != parent)
        {
            return Fail("the driving process is gone");
        }
#endif
        if (routing != "olsr" && routing != "aodv")
        {
            return Fail("--routing `" + routing + "` is not olsr or aodv (the routings whose tables --pipe reads)");
        }
        if (g_stop <= 0)
        {
            g_stop = 1e15;
        }
    }
    RngSeedManager::SetSeed(seed);
    RngSeedManager::SetRun(run);

    NodeContainer nodes;
    nodes.Create(nodesN);
    if (pipe)
    {
        MobilityHelper mobility;
        mobility.SetMobilityModel("ns3::ConstantVelocityMobilityModel");
        mobility.Install(nodes);
    }
    else
    {
        Ns2MobilityHelper(trace).Install(nodes.Begin(), nodes.End());
    }

    if (!sample.empty())
    {
        std::ifstream in(sample);
        double t;
        double last = 0;
        while (in >> t)
        {
            Simulator::Schedule(Seconds(t), &Sample, nodes);
            last = std::max(last, t);
        }
        Simulator::Stop(Seconds(last + 1e-9));
        Simulator::Run();
        Simulator::Destroy();
        return 0;
    }
    if (g_stop <= 0)
    {
        return Fail("--stop must be > 0");
    }
    g_maxInterval = 64.0 * interval;
    Ptr<Node> bs = nodes.Get(nodesN - 1);

    WifiHelper wifi;
    std::string dataMode;
    if (standard == "80211a")
    {
        wifi.SetStandard(WIFI_STANDARD_80211a);
        dataMode = "OfdmRate6Mbps";
    }
    else if (standard == "80211b")
    {
        wifi.SetStandard(WIFI_STANDARD_80211b);
        dataMode = "DsssRate1Mbps";
    }
    else if (standard == "80211g")
    {
        wifi.SetStandard(WIFI_STANDARD_80211g);
        dataMode = "ErpOfdmRate6Mbps";
    }
    else if (standard == "80211n")
    {
        wifi.SetStandard(WIFI_STANDARD_80211n);
        dataMode = "HtMcs0";
    }
    else
    {
        return Fail("--standard `" + standard + "` is not one of 80211a, 80211b, 80211g, 80211n");
    }
    wifi.SetRemoteStationManager("ns3::ConstantRateWifiManager",
                                 "DataMode", StringValue(dataMode),
                                 "ControlMode", StringValue(dataMode));

    Ptr<YansWifiChannel> chan = CreateObject<YansWifiChannel>();
    chan->SetPropagationDelayModel(CreateObject<ConstantSpeedPropagationDelayModel>());
    const double txPower = 16.0;      // dBm, ns-3's default
    const double edge = -82.0;        // dBm, the preamble detection threshold
    double bsGain = 0;
    if (channel == "disc")
    {
        Ptr<TwoRangePropagationLossModel> loss = CreateObject<TwoRangePropagationLossModel>();
        loss->Configure(rc, rbs, altitude, bs->GetObject<MobilityModel>());
        chan->SetPropagationLossModel(loss);
    }
    else if (channel == "log-distance")
    {
        // calibrated: the received power falls to the preamble detection threshold at r_c;
        // the base station's antenna gain (on transmit and receive) moves its edge to r_bs
        // (distances in 3-D: a drone at altitude h reaches it within sqrt(r_bs^2 - h^2) on the ground)
        Ptr<LogDistancePropagationLossModel> loss = CreateObject<LogDistancePropagationLossModel>();
        double ref = txPower - edge - 10.0 * exponent * std::log10(rc);
        loss->SetAttribute("Exponent", DoubleValue(exponent));
        loss->SetAttribute("ReferenceDistance", DoubleValue(1.0));
        loss->SetAttribute("ReferenceLoss", DoubleValue(ref));
        chan->SetPropagationLossModel(loss);
        bsGain = 10.0 * exponent * std::log10(rbs / rc);
    }
    else
    {
        return Fail("--channel `" + channel + "` is not disc or log-distance");
    }
    YansWifiPhyHelper phy;
    phy.SetChannel(chan);
    phy.Set("TxPowerStart", DoubleValue(txPower));
    phy.Set("TxPowerEnd", DoubleValue(txPower));
    WifiMacHelper mac;
    mac.SetType("ns3::AdhocWifiMac");
    NetDeviceContainer devs = wifi.Install(phy, mac, nodes);
    if (bsGain != 0)
    {
        Ptr<WifiPhy> bsPhy = DynamicCast<WifiNetDevice>(devs.Get(nodesN - 1))->GetPhy();
        bsPhy->SetTxGain(bsGain);
        bsPhy->SetRxGain(bsGain);
    }

    InternetStackHelper stack;
    OlsrHelper olsr;
    AodvHelper aodv;
    DsdvHelper dsdv;
    if (routing == "olsr")
    {
        stack.SetRoutingHelper(olsr);
    }
    else if (routing == "aodv")
    {
        stack.SetRoutingHelper(aodv);
    }
    else if (routing == "dsdv")
    {
        stack.SetRoutingHelper(dsdv);
    }
    else
    {
        return Fail("--routing `" + routing + "` is not olsr, aodv or dsdv");
    }
    stack.Install(nodes);
    int64_t stream = 1;
    stream += WifiHelper::AssignStreams(devs, stream);
    stream += stack.AssignStreams(nodes, stream);
    if (routing == "olsr")
    {
        stream += olsr.AssignStreams(nodes, stream);
    }
    else if (routing == "aodv")
    {
        stream += aodv.AssignStreams(nodes, stream);
    }
    Ipv4AddressHelper addr;
    addr.SetBase("10.0.0.0", "255.255.0.0");
    Ipv4InterfaceContainer ifs = addr.Assign(devs);
    Ipv4Address bsAddr = ifs.GetAddress(nodesN - 1);

    TypeId udp = UdpSocketFactory::GetTypeId();
    Ptr<Socket> sink = Socket::CreateSocket(bs, udp);
    sink->SetIpRecvTtl(true);
    sink->Bind(InetSocketAddress(Ipv4Address::GetAny(), kPort));
    sink->SetRecvCallback(MakeCallback(&Receive));

    if (!senders.empty())
    {
        std::ifstream in(senders);
        if (!in)
        {
            return Fail("cannot read --senders file " + senders);
        }
        uint32_t node;
        double start;
        while (in >> node >> start)
        {
            if (node >= nodesN - 1)
            {
                return Fail("sender " + std::to_string(node) + " is not a drone");
            }
            auto s = MakeSender(nodes.Get(node), node, interval, bsAddr);
            if (start < g_stop)
            {
                Simulator::Schedule(Seconds(start), &Send, s);
            }
        }
    }
    if (!pcap.empty())
    {
        phy.SetPcapDataLinkType(WifiPhyHelper::DLT_IEEE802_11_RADIO);
        for (uint32_t i = 0; i < nodesN; ++i)
        {
            phy.EnablePcap(pcap + "/node-" + std::to_string(i) + ".pcap", devs.Get(i), false, true);
        }
    }
    if (!ascii.empty())
    {
        AsciiTraceHelper asciiHelper;
        phy.EnableAsciiAll(asciiHelper.CreateFileStream(ascii));
    }
    FlowMonitorHelper flowHelper;
    Ptr<FlowMonitor> monitor = flowmon.empty() ? nullptr : flowHelper.InstallAll();
#ifdef SWARMSCOUT_NETANIM
    std::unique_ptr<AnimationInterface> anim;
    if (!netanim.empty())
    {
        anim = std::make_unique<AnimationInterface>(netanim);
        for (uint32_t i = 0; i + 1 < nodesN; ++i)
        {
            anim->UpdateNodeDescription(i, "drone " + std::to_string(i));
        }
        anim->UpdateNodeDescription(nodesN - 1, "base station");
        anim->UpdateNodeColor(nodesN - 1, 0, 0, 255);
    }
#else
    if (!netanim.empty())
    {
        return Fail("--netanim needs the program built with NetAnim (swarmscout.ns3.build.replay_binary(netanim=True))");
    }
#endif
    if (pipe)
    {
        std::map<uint32_t, int> index;
        g_heard.resize(nodesN);
        for (uint32_t i = 0; i < nodesN; ++i)
        {
            index[ifs.GetAddress(i).Get()] = static_cast<int>(i);
            if (routing == "olsr")
            {
                Ptr<olsr::RoutingProtocol> olsr =
                    DynamicCast<olsr::RoutingProtocol>(nodes.Get(i)->GetObject<Ipv4>()->GetRoutingProtocol());
                olsr->TraceConnectWithoutContext("Rx", MakeBoundCallback(&OlsrRx, i));
            }
        }
        std::ios::sync_with_stdio(false); // buffered reading of the commands
        std::cout << "{\"protocol\": \"swarmscout-replay-pipe\", \"version\": 1, \"nodes\": " << nodesN << "}"
                  << std::endl;
        std::string line;
        while (std::getline(std::cin, line))
        {
            std::istringstream in(line);
            std::string what;
            in >> what;
            double now = Simulator::Now().GetSeconds();
            double t = 0;
            if (what == "move")
            {
                uint32_t i;
                double x, y, vx, vy;
                if (!(in >> t >> i >> x >> y >> vx >> vy) || i >= nodesN || t < now)
                {
                    return Fail("bad command (node, or a time before " + Num(now) + " s): " + line);
                }
                double z = i == nodesN - 1 ? 0.0 : altitude;
                auto m = nodes.Get(i)->GetObject<ConstantVelocityMobilityModel>();
                Simulator::Schedule(Seconds(t) - Simulator::Now(), &Move, m, Vector(x, y, z), Vector(vx, vy, 0));
            }
            else if (what == "send")
            {
                uint32_t i;
                if (!(in >> t >> i) || i + 1 >= nodesN || t < now)
                {
                    return Fail("bad command (a drone, and no time before " + Num(now) + " s): " + line);
                }
                Simulator::Schedule(Seconds(t) - Simulator::Now(), &Send, MakeSender(nodes.Get(i), i, interval, bsAddr));
            }
            else if (what == "run")
            {
                if (!(in >> t) || t < now)
                {
                    return Fail("bad command (no time before " + Num(now) + " s): " + line);
                }
                Simulator::Stop(Seconds(t) - Simulator::Now());
                Simulator::Run();
                std::cout << "{\"t\": " << Num(Simulator::Now().GetSeconds()) << ", " << Delivery() << "}" << std::endl;
            }
            else if (what == "tables")
            {
                std::cout << "{\"t\": " << Num(now) << ", \"nodes\": " << Tables(nodes, index, routing) << "}"
                          << std::endl;
            }
            else if (what == "quit")
            {
                break;
            }
            else
            {
                return Fail("unknown command: " + line);
            }
        }
    }
    else
    {
        Simulator::Stop(Seconds(g_stop));
        Simulator::Run();
    }
    if (monitor)
    {
        monitor->CheckForLostPackets();
        monitor->SerializeToXmlFile(flowmon, true, true);
    }
    Simulator::Destroy();
#ifdef SWARMSCOUT_NETANIM
    anim.reset();
#endif
    if (!pipe)
    {
        std::cout << "{" << Delivery() << "}" << std::endl;
    }
    return 0;
}
