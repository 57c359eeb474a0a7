# An nngtl benchmark on Kubernetes: an Indexed Job runs one shard per
# completion index, a second Job merges them.
#
#   kubectl apply -f docs/cluster/bench-job.yaml          # the shards
#   kubectl wait --for=condition=complete job/nngtl-bench --timeout=2h
#   kubectl apply -f docs/cluster/bench-merge-job.yaml    # the merge
#
# The image is built from the repository (docs/cluster/Dockerfile); the
# results live on a ReadWriteMany volume claim named nngtl-bench-results.
apiVersion: batch/v1
kind: Job
metadata:
  name: nngtl-bench
spec:
  completionMode: Indexed
  completions: 8          # N, the number of shards
  parallelism: 8
  backoffLimit: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: nngtl:latest
          resources:
            requests: { cpu: "4", memory: 4Gi }
          env:
            - name: SHARDS
              value: "8"  # keep equal to completions
          command: ["/bin/sh", "-c"]
          args:
            - >-
              i=$((JOB_COMPLETION_INDEX + 1));
              nngtl bench --instances 240 --seed 4242
              --strategies uniform,biased,nn --models /opt/nngtl/models
              --threads 4 --shard "$i/$SHARDS"
              --out "/results/shard-$i"
          volumeMounts:
            - { name: results, mountPath: /results }
      volumes:
        - name: results
          persistentVolumeClaim: { claimName: nngtl-bench-results }
