# Merges the shards of docs/cluster/bench-job.yaml (apply once it completed).
apiVersion: batch/v1
kind: Job
metadata:
  name: nngtl-bench-merge
spec:
  backoffLimit: 1
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: nngtl:latest
          command: ["/bin/sh", "-c"]
          args:
            - nngtl bench merge /results/shard-* --out /results/merged
          volumeMounts:
            - { name: results, mountPath: /results }
      volumes:
        - name: results
          persistentVolumeClaim: { claimName: nngtl-bench-results }
