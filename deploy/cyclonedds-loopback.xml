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
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>60</MaxAutoParticipantIndex>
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
