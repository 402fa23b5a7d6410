# Workers: each leases one case at a time and runs it with WORKER_THREADS OpenMP threads, so
# its CPU request equals that count. Scale with kubectl scale deployment demsvc-worker
# --replicas=N; the spread constraint puts them on different nodes where it can.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: demsvc-worker
  labels:
    app.kubernetes.io/name: demsvc
    app.kubernetes.io/component: worker
spec:
  replicas: 2
  selector:
    matchLabels:
      app.kubernetes.io/name: demsvc
      app.kubernetes.io/component: worker
  template:
    metadata:
      labels:
        app.kubernetes.io/name: demsvc
        app.kubernetes.io/component: worker
    spec:
      terminationGracePeriodSeconds: 30
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
      topologySpreadConstraints:
        - maxSkew: 1
          topologyKey: kubernetes.io/hostname
          whenUnsatisfiable: ScheduleAnyway
          labelSelector:
            matchLabels:
              app.kubernetes.io/name: demsvc
              app.kubernetes.io/component: worker
      containers:
        - name: worker
          image: localhost/demsvc:latest
          imagePullPolicy: IfNotPresent
          args: ["dem-worker", "serve", "--server", "demsvc-demd:50051",
                 "--threads", "$(WORKER_THREADS)", "--work", "/work"]
          envFrom:
            - configMapRef:
                name: demsvc-config
          env:
            - name: DEM_WORKER_TOKEN_FILE
              value: /etc/demsvc/worker_token
          volumeMounts:
            - name: work
              mountPath: /work
            - name: tokens
              mountPath: /etc/demsvc
              readOnly: true
          resources:
            requests:
              cpu: "2"          # = WORKER_THREADS
              memory: 1Gi
            limits:
              cpu: "2"
              memory: 8Gi       # a `standard` case holds about 450k spheres
      volumes:
        - name: work
          emptyDir: {}
        - name: tokens
          secret:
            secretName: demsvc-tokens
            items:
              - key: worker_token
                path: worker_token
