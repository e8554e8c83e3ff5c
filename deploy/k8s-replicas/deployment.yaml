# drcd, three replicas that share one PostgreSQL store.
#
# A Deployment, unlike ../k8s's StatefulSet of one: the pods keep no state
# (the controllers and experiments are in PostgreSQL), so they need no
# identity of their own and may run side by side, during an update too.
# Any replica answers any request; a step of a controller waits for that
# controller's lease, which another replica may hold while it steps it.
# The Service drcd (../k8s/service.yaml) selects these pods by the labels
# below and sends each request to a ready one (/readyz).
apiVersion: apps/v1
kind: Deployment
metadata:
  name: drcd
  labels:
    app.kubernetes.io/name: drcd
    app.kubernetes.io/instance: drcd
    app.kubernetes.io/part-of: drc
    app.kubernetes.io/version: "0.1.0"
spec:
  replicas: 3
  selector:
    matchLabels:
      app.kubernetes.io/name: drcd
      app.kubernetes.io/instance: drcd
  # An update starts a new pod before it stops an old one: three replicas
  # keep answering throughout (a fourth pod needs room for a while).
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxSurge: 1
      maxUnavailable: 0
  template:
    metadata:
      labels:
        app.kubernetes.io/name: drcd
        app.kubernetes.io/instance: drcd
        app.kubernetes.io/part-of: drc
        app.kubernetes.io/version: "0.1.0"
      annotations:
        # For a Prometheus that discovers pods by these annotations: each
        # replica's own /metrics (no token needed).
        prometheus.io/scrape: "true"
        prometheus.io/port: "8080"
        prometheus.io/path: /metrics
    spec:
      serviceAccountName: drcd
      automountServiceAccountToken: false
      # No DRCD_SERVICE_HOST, DRCD_PORT, ... from the Service drcd in drcd's
      # own DRCD_* namespace.
      enableServiceLinks: false
      # SIGTERM: drcd stops taking requests, waits up to
      # DRCD_SHUTDOWN_GRACE_MS (10 s) for running work and exits 0.
      terminationGracePeriodSeconds: 30
      # One replica per node where there are nodes enough: a node's loss
      # then takes one replica, not all.
      topologySpreadConstraints:
        - maxSkew: 1
          topologyKey: kubernetes.io/hostname
          whenUnsatisfiable: ScheduleAnyway
          labelSelector:
            matchLabels:
              app.kubernetes.io/name: drcd
              app.kubernetes.io/instance: drcd
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        # The tokens file is group 10001: drcd reads it as the group.
        fsGroup: 10001
        fsGroupChangePolicy: OnRootMismatch
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: drcd
          image: localhost/drcd:0.1.0
          imagePullPolicy: IfNotPresent
          # ../k8s/configmap.yaml's settings. DDS is off there; replicas on
          # one domain answer each measurement once (the replica that
          # answers for its controller), but a plant then needs the pods'
          # own addresses as peers, which only ../k8s's headless Service
          # gave (for its one pod).
          envFrom:
            - configMapRef:
                name: drcd-env
          # The store: the URL holds the password of the Secret
          # drc-postgres, which PostgreSQL's cluster was made with, so the
          # two cannot disagree. $(DRC_POSTGRES_PASSWORD) is replaced by the
          # kubelet with the variable above it. The host is the Service
          # drc-postgres (postgres-service.yaml); role and database are
          # those of postgres-statefulset.yaml.
          env:
            - name: DRC_POSTGRES_PASSWORD
              valueFrom:
                secretKeyRef:
                  name: drc-postgres
                  key: password
            - name: DRCD_STORE
              value: postgresql://drcd:$(DRC_POSTGRES_PASSWORD)@drc-postgres:5432/drc
          ports:
            - name: http
              containerPort: 8080
              protocol: TCP
          # As in ../k8s/statefulset.yaml: the probes are answered by HTTP
          # threads that never solve. Startup: drcd listens once it has
          # opened the store and loaded the controllers.
          startupProbe:
            httpGet:
              path: /healthz
              port: http
            periodSeconds: 2
            timeoutSeconds: 2
            failureThreshold: 60
          livenessProbe:
            httpGet:
              path: /healthz
              port: http
            periodSeconds: 10
            timeoutSeconds: 3
            failureThreshold: 3
          # Readiness: a solver worker is alive and the store answers; a
          # replica that is not ready gets no requests from the Service.
          readinessProbe:
            httpGet:
              path: /readyz
              port: http
            periodSeconds: 5
            timeoutSeconds: 3
            failureThreshold: 2
          # Requests = limits (Guaranteed QoS), sized as in
          # ../k8s/statefulset.yaml: 2 CPUs for the two solver workers,
          # 2 x DRCD_WORKER_MEMORY_MB (4096 MiB) + 1 GiB of memory.
          resources:
            requests:
              cpu: "2"
              memory: 9Gi
            limits:
              cpu: "2"
              memory: 9Gi
          securityContext:
            allowPrivilegeEscalation: false
            privileged: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
            runAsNonRoot: true
            runAsUser: 10001
            runAsGroup: 10001
            seccompProfile:
              type: RuntimeDefault
          volumeMounts:
            # DRCD_DATA_DIR of the settings: with DRCD_STORE it holds no
            # store, so an emptyDir (it dies with the pod) on the
            # read-only root.
            - name: data
              mountPath: /var/lib/drcd
            - name: tokens
              mountPath: /run/secrets/drcd
              readOnly: true
            - name: dds-config
              mountPath: /etc/drcd/dds-config
              readOnly: true
            - name: tmp
              mountPath: /tmp
      volumes:
        - name: data
          emptyDir:
            sizeLimit: 64Mi
        - name: tokens
          secret:
            secretName: drcd-tokens
            defaultMode: 288  # 0440
            items:
              - key: tokens
                path: tokens
        - name: dds-config
          configMap:
            name: drcd-dds
            defaultMode: 292  # 0444
            items:
              - key: profile.xml
                path: profile.xml
        - name: tmp
          emptyDir:
            sizeLimit: 64Mi
