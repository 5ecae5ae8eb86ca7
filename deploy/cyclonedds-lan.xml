<?xml version="1.0" encoding="UTF-8"?>
<!-- SPDX-License-Identifier: MIT
     A LAN with multicast. Cyclone picks the interface itself (autodetermine: the first up,
     multicast-capable, non-loopback one), so the file works whatever the interface is called
     (Debian 12 names them ens*/enp*). On a host with several networks name the one that faces the
     cluster instead: <NetworkInterface name="enp1s0"/> (`ip -br link` lists them). Servers and
     clients on the same domain id find each other by SPDP multicast.
     Use: CYCLONEDDS_URI=file:///etc/winnow/cyclonedds-lan.xml -->
<CycloneDDS xmlns="https://cdds.io/config"><Domain Id="any">
  <General><Interfaces><NetworkInterface autodetermine="true"/></Interfaces>
           <AllowMulticast>true</AllowMulticast></General>
  <Discovery><ParticipantIndex>auto</ParticipantIndex>
             <MaxAutoParticipantIndex>100</MaxAutoParticipantIndex>
             <LeaseDuration>5s</LeaseDuration></Discovery>
</Domain></CycloneDDS>
