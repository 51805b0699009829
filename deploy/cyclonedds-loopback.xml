<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS profile for trajlib's tests and demo: everything on the loopback interface,
     unicast discovery (lo has no multicast), room for many processes on one machine.
     Use it with: CYCLONEDDS_URI=file://$PWD/deploy/cyclonedds-loopback.xml, or --config. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface address="127.0.0.1"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <!-- Library imports and exports are single samples of up to 64 MiB. -->
      <MaxMessageSize>65500B</MaxMessageSize>
    </General>
    <Discovery>
      <!-- Participants announce themselves (SPDP) every min(LeaseDuration - 2 s, SPDPInterval),
           and write their liveliness (PMD) as often; each announcement wakes the receive and
           event threads of every other participant at once. With 17 participants (16 robot clients and the server) on two
           cores, the default 10 s lease gave one such wake-up of all processes every half
           second, and those wake-ups were what the policy replies waited behind (perf sched:
           190 and 84 of 325 delays over 0.4 ms of the data path were behind Cyclone's recv
           and tev threads). A 60 s lease and 30 s announcements removed those delays (14
           over 0.4 ms in the same 5 s window) and, in ten alternating 10 s runs of
           bench-policy-query's 16 processes at 100 Hz, brought the median p99 from 0.58 to
           0.43 ms (runs over 1 ms: 1 of 10, before 3 of 10).
           The price: a participant that dies without leaving (SIGKILL, a cable pulled) is
           dropped after 60 s instead of 10 s; one that exits cleanly leaves at once. -->
      <LeaseDuration>60s</LeaseDuration>
      <!-- Cyclone's default, written out: announcements every 30 s, not every 58 s. -->
      <SPDPInterval>30s</SPDPInterval>
      <!-- Each process (not each participant: a process's participants share one DDSI
           instance) takes a participant index, the first in 0..MaxAutoParticipantIndex whose
           unicast ports are free, and peers are found by sending to the ports of every index
           of each Peer. Cyclone's ports for index i on domain D are 7400 + 250 D + 10 + 2 i
           (discovery) and + 11 + 2 i (data): a domain's block of 250 ports holds 120 indices,
           and more would take the next domain's ports. So the unicast data port is the
           discovery port (Cyclone then opens one socket for both) and indices are one port
           apart: 7410 + 250 D + i, 150 processes per host in the domain's own block (up to
           240 would fit). The multicast ports (7400 + 250 D, + 1) keep the standard mapping,
           so other DDS implementations still discover by multicast on a LAN.
           deploy/check-participants starts 130 processes on this profile. -->
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>149</MaxAutoParticipantIndex>
      <Ports>
        <ParticipantGain>1</ParticipantGain>
        <UnicastMetaOffset>10</UnicastMetaOffset>
        <UnicastDataOffset>10</UnicastDataOffset>
      </Ports>
      <Peers>
        <Peer Address="127.0.0.1"/>
      </Peers>
    </Discovery>
    <Internal>
      <SocketReceiveBufferSize min="default"/>
    </Internal>
    <Tracing>
      <Verbosity>warning</Verbosity>
      <OutputFile>stderr</OutputFile>
    </Tracing>
  </Domain>
</CycloneDDS>
