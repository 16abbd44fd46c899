# A sweep cut into 4 shards as a Kubernetes Indexed Job: pod k gets
# JOB_COMPLETION_INDEX=k (0..3) and runs shard k+1/4 (`--shard auto --shards 4`;
# keep --shards equal to `completions`). The study and the shards live on a
# shared volume (a ReadWriteMany claim, `roadwear-data` here); after the Job
# completes, merge them (k8s-merge-job.yaml, or anywhere the volume is mounted):
#
#   kubectl apply -f k8s-indexed-job.yaml
#   kubectl wait --for=condition=complete job/roadwear-sweep --timeout=24h
#   kubectl apply -f k8s-merge-job.yaml
#
# The image needs the `roadwear` binary (`cargo build --release`, copy
# target/release/roadwear into any small image).
apiVersion: batch/v1
kind: Job
metadata:
  name: roadwear-sweep
spec:
  completionMode: Indexed
  completions: 4
  parallelism: 4
  backoffLimitPerIndex: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: roadwear:latest
          command: ["/bin/sh", "-c"]
          args:
            - >-
              roadwear sweep /data/study.toml --shard auto --shards 4
              --out /data/out/shard-$JOB_COMPLETION_INDEX --force
          resources:
            requests: {cpu: "1", memory: 512Mi}
          volumeMounts:
            - {name: data, mountPath: /data}
      volumes:
        - name: data
          persistentVolumeClaim: {claimName: roadwear-data}
