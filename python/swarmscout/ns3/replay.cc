// swarmscout-replay: one mission's mobility (an ns-2 trace) replayed in ns-3, with 802.11 ad hoc
// radios, a routing protocol, and UDP notifications from the drones that know of the target to
// the base station (the trace's last node). Built by swarmscout.ns3.build against the headers
// and libraries of the `ns3` wheel; driven by swarmscout.ns3.replay, which writes its inputs.
//
// Two modes:
//   --sample=FILE   read times (s, one a line) and print every node's position at each of them
//                   ("t node x y z" lines) after the trace is installed; nothing else runs.
//   otherwise       replay the run and print one JSON object with what happened.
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

#include <cmath>
#include <cstring>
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
    uint64_t sent{0};
    uint64_t received{0};
};

Outcome g_out;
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
        g_out.delivered = true;
        g_out.time = Simulator::Now().GetSeconds();
        g_out.from = static_cast<int>(sender);
        // every router on the way decremented the TTL once; links = routers + 1
        g_out.hops = p->PeekPacketTag(ttl) ? static_cast<int>(kTtl) - static_cast<int>(ttl.GetTtl()) + 1 : -1;
        Simulator::Stop();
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
    cmd.Parse(argc, argv);
    if (trace.empty() || nodesN < 2)
    {
        return Fail("--trace and --nodes (>= 2) are required");
    }
    RngSeedManager::SetSeed(seed);
    RngSeedManager::SetRun(run);

    NodeContainer nodes;
    nodes.Create(nodesN);
    Ns2MobilityHelper(trace).Install(nodes.Begin(), nodes.End());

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
            auto s = std::make_shared<Sender>();
            s->node = node;
            s->interval = interval;
            s->socket = Socket::CreateSocket(nodes.Get(node), udp);
            s->socket->SetIpTtl(kTtl);
            s->socket->Connect(InetSocketAddress(bsAddr, kPort));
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
    Simulator::Stop(Seconds(g_stop));
    Simulator::Run();
    if (monitor)
    {
        monitor->CheckForLostPackets();
        monitor->SerializeToXmlFile(flowmon, true, true);
    }
    Simulator::Destroy();
#ifdef SWARMSCOUT_NETANIM
    anim.reset();
#endif
    std::ostringstream when;
    when << std::setprecision(17) << g_out.time;
    std::cout << "{\"delivered\": " << (g_out.delivered ? "true" : "false")
              << ", \"time\": " << (g_out.delivered ? when.str() : std::string("null"))
              << ", \"hops\": " << g_out.hops << ", \"from\": " << g_out.from << ", \"sent\": " << g_out.sent
              << ", \"received\": " << g_out.received << "}" << std::endl;
    return 0;
}
