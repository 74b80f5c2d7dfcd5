# A crashsweep sweep as a Kubernetes Indexed Job: one shard per completion index (the shard
# index comes from JOB_COMPLETION_INDEX, the count from CRASHSWEEP_SHARDS, which must equal
# `completions`). Shards land in a shared volume; merge them afterwards:
#   crashsweep merge /results/merged /results/shard-*
apiVersion: batch/v1
kind: Job
metadata:
  name: crashsweep
spec:
  completionMode: Indexed
  completions: 16
  parallelism: 16
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: sweep
          image: registry.example.com/crashsweep:0.1.0   # an image with the crashsweep binary and configs/
          command: ["/bin/sh", "-c"]
          args:
            - crashsweep sweep /app/configs/sweep_default.toml --out /results/shard-$(JOB_COMPLETION_INDEX) --backend auto
          env:
            - name: CRASHSWEEP_SHARDS
              value: "16"
          resources:
            limits:
              nvidia.com/gpu: 1
          volumeMounts:
            - name: results
              mountPath: /results
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: crashsweep-results
