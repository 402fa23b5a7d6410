# The address workers and clients use inside the cluster: demsvc-demd:50051.
apiVersion: v1
kind: Service
metadata:
  name: demsvc-demd
  labels:
    app.kubernetes.io/name: demsvc
    app.kubernetes.io/component: demd
spec:
  selector:
    app.kubernetes.io/name: demsvc
    app.kubernetes.io/component: demd
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
