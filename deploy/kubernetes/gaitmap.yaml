# gaitmap on Kubernetes: one master (a StatefulSet with a persistent volume for its run
# directory, so a restarted pod resumes from its checkpoint), a Service for the workers and
# adaptation clients, and a worker Deployment to scale with `kubectl scale`.
#
#   kubectl create secret generic gaitmap-token --from-literal=token="$(head -c 24 /dev/urandom | base64)"
#   kubectl apply -f deploy/kubernetes/gaitmap.yaml
#   kubectl scale deployment gaitmap-worker --replicas=100
#
# The image is built from deploy/Containerfile; push it where the cluster can pull it and set
# `image:` below.
apiVersion: v1
kind: Service
metadata:
  name: gaitmap-master
spec:
  selector:
    app: gaitmap-master
  ports:
    - name: grpc
      port: 50051
    - name: http
      port: 9090
---
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: gaitmap-master
spec:
  serviceName: gaitmap-master
  replicas: 1
  selector:
    matchLabels:
      app: gaitmap-master
  template:
    metadata:
      labels:
        app: gaitmap-master
    spec:
      # SIGTERM makes the master write a checkpoint; give it time to do so.
      terminationGracePeriodSeconds: 120
      containers:
        - name: master
          image: gaitmap:latest
          command: ["/bin/sh", "-c"]
          # Resume the run on the volume if there is one, else start it.
          args:
            - >-
              if [ -f /data/run/config.toml ]; then
              exec gaitmap-master resume /data/run --listen 0.0.0.0:50051 --http 0.0.0.0:9090;
              else
              exec gaitmap-master run --preset paper-20k --out /data/run --cvt-cache /data/cache
              --listen 0.0.0.0:50051 --http 0.0.0.0:9090;
              fi
          env:
            - name: GAITMAP_TOKEN
              valueFrom:
                secretKeyRef:
                  name: gaitmap-token
                  key: token
          ports:
            - containerPort: 50051
            - containerPort: 9090
          readinessProbe:
            httpGet:
              path: /status
              port: 9090
          resources:
            requests:
              cpu: "1"
              memory: 1Gi
          volumeMounts:
            - name: data
              mountPath: /data
  volumeClaimTemplates:
    - metadata:
        name: data
      spec:
        accessModes: ["ReadWriteOnce"]
        resources:
          requests:
            storage: 10Gi
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: gaitmap-worker
spec:
  replicas: 4
  selector:
    matchLabels:
      app: gaitmap-worker
  template:
    metadata:
      labels:
        app: gaitmap-worker
    spec:
      # On SIGTERM a worker hands its chunks back before it exits.
      terminationGracePeriodSeconds: 30
      containers:
        - name: worker
          image: gaitmap:latest
          command: ["gaitmap-worker", "--master", "http://gaitmap-master:50051", "--threads", "2", "--give-up-after", "3600"]
          env:
            - name: GAITMAP_TOKEN
              valueFrom:
                secretKeyRef:
                  name: gaitmap-token
                  key: token
          resources:
            requests:
              cpu: "2"
              memory: 256Mi
            limits:
              cpu: "2"
