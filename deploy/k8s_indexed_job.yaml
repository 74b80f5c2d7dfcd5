# A crashsweep sweep as a Kubernetes Indexed Job: one shard per completion index (the shard
# index comes from JOB_COMPLETION_INDEX, which runs 0 .. completions-1, the count from
# CRASHSWEEP_SHARDS, which must equal `completions`). Shards land in a volume all pods share
# (ReadWriteMany when pods run on several nodes); merge them afterwards, e.g. as a second Job or
# `kubectl run` with the same image and volume:
#   crashsweep merge /results/merged /results/shard-*
#
# The image: deploy/Dockerfile (`docker build -f deploy/Dockerfile -t crashsweep:0.1.0 .`, then
# push it where the cluster pulls from and name that here): crashsweep on its PATH, Mesa's
# lavapipe, the configs under /app/configs. CPU-only as written (backend auto falls back to the
# CPU path); on GPU nodes uncomment the nvidia.com/gpu limit.
#
# Output directories: two pods can never write the same shard directory: crashsweep takes an
# exclusive lock on --out, and a second writer exits with code 2 (this can happen when a
# replacement pod starts while the old one is still terminating). A pod that failed leaves no
# shard directory (results are moved into place only when complete); with --resume its retry
# (backoffLimitPerIndex) continues from the checkpoint the failed pod kept in the volume (a
# pod's SIGTERM keeps it too), or starts from the beginning when there is none. Rerunning into
# an existing shard directory needs --force added to the command.
apiVersion: batch/v1
kind: Job
metadata:
  name: crashsweep
spec:
  completionMode: Indexed
  completions: 16
  parallelism: 16
  backoffLimitPerIndex: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: sweep
          image: crashsweep:0.1.0   # deploy/Dockerfile's image, as your registry names it
          command: ["/bin/sh", "-c"]
          args:
            - crashsweep sweep /app/configs/sweep_default.toml --out /results/shard-$(JOB_COMPLETION_INDEX) --resume --progress log
          env:
            - name: CRASHSWEEP_SHARDS
              value: "16"
          resources:
            requests:
              cpu: "2"
            # limits:
            #   nvidia.com/gpu: 1
          volumeMounts:
            - name: results
              mountPath: /results
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: crashsweep-results
