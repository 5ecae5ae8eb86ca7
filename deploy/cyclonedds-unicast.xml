<?xml version="1.0" encoding="UTF-8"?>
<!-- SPDX-License-Identifier: MIT
     Networks without multicast (clouds, VPNs): unicast discovery through a list of peers. Put the
     address of every server host (and of the clients, or let clients find servers) in <Peers>;
     replace the example addresses (documentation range 192.0.2.0/24). The interface is chosen by
     Cyclone (autodetermine); on a host with several networks name it: <NetworkInterface name="enp1s0"/>.
     Use: CYCLONEDDS_URI=file:///etc/winnow/cyclonedds-unicast.xml -->
<CycloneDDS xmlns="https://cdds.io/config"><Domain Id="any">
  <General><Interfaces><NetworkInterface autodetermine="true"/></Interfaces>
           <AllowMulticast>false</AllowMulticast></General>
  <Discovery><ParticipantIndex>auto</ParticipantIndex>
             <MaxAutoParticipantIndex>100</MaxAutoParticipantIndex>
             <LeaseDuration>5s</LeaseDuration>
             <Peers><Peer address="192.0.2.10"/><Peer address="192.0.2.11"/><Peer address="192.0.2.12"/></Peers>
  </Discovery>
</Domain></CycloneDDS>
