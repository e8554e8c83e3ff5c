<!--
  drcd's DDS endpoint on a real network interface: the profile for a plant
  whose controller talks DDS across a network, where the built-in loopback
  profile (api/dds/cyclonedds-loopback.xml, drcd's default) reaches only
  processes on the same host.

  Use it with
    DRCD_DDS_CONFIG=file:///etc/drcd/dds/network-interface.xml
    DRC_DDS_INTERFACE=eth0       the interface's name, as `ip link` shows it
                                 (default eth0: a container's interface);
                                 Cyclone DDS reads it from this file, it is
                                 not one of drcd's DRCD_* settings
  (in the image the file is at that path; elsewhere give its own path).

  Discovery is the DDS default: participants announce themselves by
  multicast on that interface. On a network without multicast (many clouds
  and Wi-Fi networks), set AllowMulticast to false and list the plant's
  addresses under Peers, as the commented lines show.

  DDS has no authentication of its own: any participant of the domain may
  step any controller whose id it knows (drcd says so at start). Keep the
  domain on a network of the plant's own, or govern it with DDS Security.
-->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="${DRC_DDS_INTERFACE:-eth0}"/>
      </Interfaces>
      <!-- <AllowMulticast>false</AllowMulticast> -->
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>20</MaxAutoParticipantIndex>
      <!--
      <Peers>
        <Peer address="192.0.2.10"/>
      </Peers>
      -->
    </Discovery>
  </Domain>
</CycloneDDS>
