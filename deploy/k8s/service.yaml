# Two Services select the one drcd pod:
#   drcd       the address HTTP clients use (http://drcd.NAMESPACE.svc:8080),
#              a stable virtual IP that routes only to a ready pod (/readyz);
#   drcd-pods  headless (no virtual IP): the StatefulSet's governing Service,
#              which gives the pod its DNS name
#              drcd-0.drcd-pods.NAMESPACE.svc.cluster.local. DDS needs that
#              name rather than the virtual IP: participants exchange their
#              own addresses in discovery, so a plant must reach the pod
#              itself (list that name as a Peer in the plant's profile).
apiVersion: v1
kind: Service
metadata:
  name: drcd
  labels:
    app.kubernetes.io/name: drcd
    app.kubernetes.io/part-of: drc
spec:
  type: ClusterIP
  selector:
    app.kubernetes.io/name: drcd
    app.kubernetes.io/instance: drcd
  ports:
    - name: http
      port: 8080
      targetPort: http
      protocol: TCP
      appProtocol: http
---
apiVersion: v1
kind: Service
metadata:
  name: drcd-pods
  labels:
    app.kubernetes.io/name: drcd
    app.kubernetes.io/part-of: drc
spec:
  clusterIP: None
  selector:
    app.kubernetes.io/name: drcd
    app.kubernetes.io/instance: drcd
  # Only a ready drcd is published in DNS, as for the Service above.
  publishNotReadyAddresses: false
  ports:
    - name: http
      port: 8080
      targetPort: http
      protocol: TCP
      appProtocol: http
