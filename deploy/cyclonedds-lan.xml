<?xml version="1.0" encoding="UTF-8"?>
<!-- SPDX-License-Identifier: MIT
     A LAN with multicast: name the interface that faces the cluster network (here eth0) on every
     host. Servers and clients on the same domain id find each other by SPDP multicast.
     Use: CYCLONEDDS_URI=file:///etc/winnow/cyclonedds-lan.xml -->
<CycloneDDS xmlns="https://cdds.io/config"><Domain Id="any">
  <General><Interfaces><NetworkInterface name="eth0"/></Interfaces>
           <AllowMulticast>true</AllowMulticast></General>
  <Discovery><ParticipantIndex>auto</ParticipantIndex>
             <MaxAutoParticipantIndex>100</MaxAutoParticipantIndex>
             <LeaseDuration>5s</LeaseDuration></Discovery>
</Domain></CycloneDDS>
