# demd: one replica (SQLite is one writer) with its database and artifacts on a
# PersistentVolumeClaim. On SIGTERM it hands running cases back and flushes, within the grace
# period.
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: demsvc-demd
  labels:
    app.kubernetes.io/name: demsvc
    app.kubernetes.io/component: demd
spec:
  serviceName: demsvc-demd
  replicas: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: demsvc
      app.kubernetes.io/component: demd
  template:
    metadata:
      labels:
        app.kubernetes.io/name: demsvc
        app.kubernetes.io/component: demd
    spec:
      terminationGracePeriodSeconds: 30
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
      containers:
        - name: demd
          image: localhost/demsvc:latest
          imagePullPolicy: IfNotPresent
          args: ["demd", "--listen", "0.0.0.0:50051", "--data", "/var/lib/demd",
                 "--tokens", "/etc/demsvc/tokens",
                 "--lease-seconds", "$(LEASE_SECONDS)", "--max-attempts", "$(MAX_ATTEMPTS)",
                 "--log-level", "$(LOG_LEVEL)"]
          envFrom:
            - configMapRef:
                name: demsvc-config
          ports:
            - name: grpc
              containerPort: 50051
          volumeMounts:
            - name: data
              mountPath: /var/lib/demd
            - name: tokens
              mountPath: /etc/demsvc
              readOnly: true
          readinessProbe:
            exec:
              command: ["demctl", "health"]
            periodSeconds: 10
          livenessProbe:
            exec:
              command: ["demctl", "health"]
            initialDelaySeconds: 10
            periodSeconds: 20
          resources:
            requests:
              cpu: 250m
              memory: 256Mi
            limits:
              memory: 2Gi
      volumes:
        - name: tokens
          secret:
            secretName: demsvc-tokens
            items:
              - key: tokens
                path: tokens
  volumeClaimTemplates:
    - metadata:
        name: data
      spec:
        accessModes: ["ReadWriteOnce"]
        resources:
          requests:
            storage: 20Gi
