<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS profile for a robot LAN: the server and the robots on several hosts of one
     network, discovered by multicast on one named interface. Installed as
     /etc/trajlib/lan.xml; the unit's default (/etc/default/trajlib-server).
     The interface is the environment variable TRAJLIB_DDS_INTERFACE (eth0 when unset; `ip -br
     link` lists them), which Cyclone expands when it reads this file: set it in
     /etc/default/trajlib-server for the server and in the environment of every robot and
     client program (with CYCLONEDDS_URI=file:///etc/trajlib/lan.xml). Every host of the
     deployment needs the same domain id (the server's and every client's --domain). -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="${TRAJLIB_DDS_INTERFACE:-eth0}" multicast="true"/>
      </Interfaces>
      <!-- Multicast for participant discovery (SPDP, to 239.255.0.1 port 7400 + 250 D, the
           standard address and port every DDS implementation uses) and unicast for
           everything else: Wi-Fi sends multicast as broadcast at its lowest rate, so robots
           on Wi-Fi would pay for every reply sent by multicast. "true" lets Cyclone send data
           by multicast to many readers at once (the servers' announcements) on a wired LAN. -->
      <AllowMulticast>spdp</AllowMulticast>
      <!-- Library imports and exports are single samples of up to 64 MiB: Cyclone cuts them
           into fragments of MaxMessageSize (UDP's largest datagram; the IP layer fragments
           it again on the wire) and resends lost ones on request. -->
      <MaxMessageSize>65500B</MaxMessageSize>
    </General>
    <Discovery>
      <!-- As in cyclonedds-loopback.xml: a 60 s lease and SPDP announcements every 30 s keep
           the discovery traffic of many robot processes off the policy replies; a robot that
           drops off the network without leaving is forgotten after 60 s (Cyclone's default:
           10 s), one that exits cleanly at once. -->
      <LeaseDuration>60s</LeaseDuration>
      <SPDPInterval>30s</SPDPInterval>
      <!-- Participant indices and ports as in cyclonedds-loopback.xml: each process on a host
           takes one unicast port, 7410 + 250 D + i for index i in 0..149, so 150 processes per
           host and one port range per domain to open in a firewall (UDP 7400 + 250 D to
           7559 + 250 D). Unicast peers for a network without multicast:
           <Peers><Peer Address="server-host"/></Peers> here (every host listing the others). -->
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>149</MaxAutoParticipantIndex>
      <Ports>
        <ParticipantGain>1</ParticipantGain>
        <UnicastMetaOffset>10</UnicastMetaOffset>
        <UnicastDataOffset>10</UnicastDataOffset>
      </Ports>
    </Discovery>
    <Internal>
      <!-- Room for the fragments of a large import arriving at the wire's speed: up to 8 MiB,
           as much as the kernel grants (net.core.rmem_max; Debian's default is 208 KiB, so
           raise it with sysctl on the server: net.core.rmem_max=8388608). -->
      <SocketReceiveBufferSize min="default" max="8MiB"/>
    </Internal>
    <Tracing>
      <Verbosity>warning</Verbosity>
      <OutputFile>stderr</OutputFile>
    </Tracing>
  </Domain>
</CycloneDDS>
