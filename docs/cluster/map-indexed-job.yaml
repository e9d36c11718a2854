# A sharded dexterity map as a Kubernetes Indexed Job: pod I of N builds
# shard I/N into /work/parts/part-I.dexmap on a shared volume. A failed pod is
# retried with the same index and resumes from its checkpoint. When the Job is
# complete, map-merge-job.yaml merges the parts.
#
#   kubectl apply -f map-indexed-job.yaml
#   kubectl wait --for=condition=complete --timeout=24h job/dexspace-map
#   kubectl apply -f map-merge-job.yaml
#
# `completions` must equal `--shards`. Every pod must use the same settings.
apiVersion: batch/v1
kind: Job
metadata:
  name: dexspace-map
spec:
  completionMode: Indexed
  completions: 4
  parallelism: 4
  backoffLimit: 8
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: map
          image: dexspace:0.1.0
          env:
            - name: WORK
              value: /work
          resources:
            requests:
              cpu: "1"
          # --shard auto: I from JOB_COMPLETION_INDEX, N from --shards.
          command: ["/bin/sh", "-c", "mkdir -p \"$WORK/parts\" && exec dexspace map --robot paper-7r --lock 6=149 --voxel 2 --samples 20000 --attitudes euler:120 --quiet --shard auto --shards 4 --checkpoint \"$WORK/checkpoints/index-$JOB_COMPLETION_INDEX\" --out \"$WORK/parts/part-$JOB_COMPLETION_INDEX.dexmap\""]
          volumeMounts:
            - name: work
              mountPath: /work
      volumes:
        - name: work
          persistentVolumeClaim:
            claimName: dexspace-work
