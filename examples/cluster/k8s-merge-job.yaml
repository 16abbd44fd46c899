# The merge of k8s-indexed-job.yaml's shards: apply it after roadwear-sweep has
# completed (Kubernetes Jobs have no dependency between them: `kubectl wait`, or
# a workflow engine). merge refuses a missing, duplicated or unfinished shard.
apiVersion: batch/v1
kind: Job
metadata:
  name: roadwear-merge
spec:
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: roadwear:latest
          command: ["/bin/sh", "-c"]
          args: ["roadwear merge /data/out/shard-* --out /data/out/merged --force"]
          volumeMounts:
            - {name: data, mountPath: /data}
      volumes:
        - name: data
          persistentVolumeClaim: {claimName: roadwear-data}
