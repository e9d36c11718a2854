# Merges the parts of map-indexed-job.yaml into /work/map.dexmap, the bytes of
# an unsharded build. Apply it once job/dexspace-map is complete; it fails
# (exit code 2, naming the part) if a part is missing, duplicated or mismatched.
apiVersion: batch/v1
kind: Job
metadata:
  name: dexspace-merge
spec:
  backoffLimit: 0
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: dexspace:0.1.0
          env:
            - name: WORK
              value: /work
          command: ["/bin/sh", "-c", "exec dexspace merge --out \"$WORK/map.dexmap\" \"$WORK\"/parts/part-*.dexmap"]
          volumeMounts:
            - name: work
              mountPath: /work
      volumes:
        - name: work
          persistentVolumeClaim:
            claimName: dexspace-work
