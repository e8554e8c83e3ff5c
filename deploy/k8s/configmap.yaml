# drcd's settings, as the DRCD_* variables it reads at start (`drcd --help`
# lists them all; server/daemon/daemon_options.cc defines them). The pod
# takes every key of drcd-env as a variable (envFrom), so this map holds
# only DRCD_* settings; the validator refuses a key drcd does not know (a
# misspelled one would be ignored silently). Settings not listed keep their
# defaults. Values are quoted: they must be strings, and an unquoted off or
# 2 would be YAML's false or a number.
# Changing a value takes effect with `kubectl rollout restart statefulset/drcd`.
apiVersion: v1
kind: ConfigMap
metadata:
  name: drcd-env
  labels:
    app.kubernetes.io/name: drcd
    app.kubernetes.io/part-of: drc
data:
  # All interfaces of the pod, the port of the Service and probes. drcd
  # refuses a non-loopback address without DRCD_TOKENS.
  DRCD_LISTEN: "0.0.0.0:8080"
  # The PersistentVolumeClaim's mount (statefulset.yaml): the SQLite store
  # and its WAL, the only place drcd writes.
  DRCD_DATA_DIR: "/var/lib/drcd"
  # The Secret drcd-tokens, mounted at /run/secrets/drcd.
  DRCD_TOKENS: "/run/secrets/drcd/tokens"
  # power: an acknowledged step is fsynced, so it survives the node losing
  # power, not only the pod being killed (process).
  DRCD_DURABILITY: "power"
  # Two solver processes for the two CPUs the pod requests.
  DRCD_WORKERS: "2"
  # Each worker's address space (RLIMIT_AS), in MiB. The container's memory
  # limit is sized from it (statefulset.yaml): change both together.
  DRCD_WORKER_MEMORY_MB: "4096"
  DRCD_QUEUE: "64"
  # SIGTERM waits this long for running work; the pod's
  # terminationGracePeriodSeconds must leave more than that.
  DRCD_SHUTDOWN_GRACE_MS: "10000"
  # DDS is off here: inside a cluster most plants talk HTTP. To turn it on,
  # set DRCD_DDS to "on", check the profile below (interface, peers), apply
  # and restart drcd; a plant then lists
  # drcd-0.drcd-pods.NAMESPACE.svc.cluster.local as a Peer and uses the same
  # domain. /readyz then also requires a live DDS participant.
  DRCD_DDS: "off"
  # One drcd per domain: a second drcd on the same domain would answer for
  # the first one's controllers.
  DRCD_DDS_DOMAIN: "0"
  # The profile below, mounted from drcd-dds (it does not shadow the image's
  # own profiles in /etc/drcd/dds).
  DRCD_DDS_CONFIG: "file:///etc/drcd/dds-config/profile.xml"
---
# drcd's DDS profile (Cyclone DDS XML) for the pod's network interface,
# mounted at /etc/drcd/dds-config/profile.xml and read only when DRCD_DDS is
# "on". The image's own profiles are the loopback one (drcd's default, which
# reaches only processes in the same pod) and network-interface.xml, which
# discovers peers by multicast: most pod networks carry no multicast, so
# this one discovers by unicast.
apiVersion: v1
kind: ConfigMap
metadata:
  name: drcd-dds
  labels:
    app.kubernetes.io/name: drcd
    app.kubernetes.io/part-of: drc
data:
  profile.xml: |
    <?xml version="1.0" encoding="UTF-8"?>
    <!--
      eth0 is the interface a pod gets from its network plugin (with
      several networks, e.g. Multus, name the one the plants are on).
      No multicast: discovery goes to unicast peers. drcd answers the
      participants that contact it, so the plants need not be listed here
      if each lists drcd (drcd-0.drcd-pods.NAMESPACE.svc.cluster.local);
      list the plants under Peers for drcd to find them first. Discovery
      and data use UDP ports from 7400 + 250 * domain (7410 and 7411 for
      domain 0, participant index 0): a NetworkPolicy must allow them.
      DDS has no authentication of its own: any participant of the domain
      may step any controller whose id it knows.
    -->
    <CycloneDDS xmlns="https://cdds.io/config">
      <Domain Id="any">
        <General>
          <Interfaces>
            <NetworkInterface name="eth0" multicast="false"/>
          </Interfaces>
          <AllowMulticast>false</AllowMulticast>
        </General>
        <Discovery>
          <ParticipantIndex>auto</ParticipantIndex>
          <MaxAutoParticipantIndex>20</MaxAutoParticipantIndex>
          <!--
          <Peers>
            <Peer address="plant-0.plant.NAMESPACE.svc.cluster.local"/>
          </Peers>
          -->
        </Discovery>
      </Domain>
    </CycloneDDS>
