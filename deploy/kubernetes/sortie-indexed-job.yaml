# One experiment as a Kubernetes Indexed Job: pod K of N runs shard K/N
# (JOB_COMPLETION_INDEX is set by Kubernetes for Indexed Jobs) into its own folder on a shared
# volume. Merge afterwards: `sortie report /results/smoke/shard-*`.
#
#   kubectl apply -f deploy/kubernetes/sortie-indexed-job.yaml
#
# The image is yours to build (any image with the `sortie` binary and the repository's
# scenarios/ at /sortie); the volume claim must be ReadWriteMany so every pod can write.
apiVersion: batch/v1
kind: Job
metadata:
  name: sortie-engine-smoke
spec:
  completionMode: Indexed
  completions: 8          # N shards
  parallelism: 8
  backoffLimitPerIndex: 2 # a failed pod re-runs its shard; --resume skips finished runs
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: sortie
          image: registry.example.org/sortie:latest
          workingDir: /sortie
          env:
            - name: SHARDS
              value: "8"  # keep equal to completions
          command: ["/bin/sh", "-c"]
          args:
            - >-
              sortie batch scenarios/experiments/engine_smoke.ron
              --out /results/smoke/shard-${JOB_COMPLETION_INDEX}
              --shard ${JOB_COMPLETION_INDEX}/${SHARDS}
              --jobs 2 --resume
          resources:
            requests: { cpu: "2", memory: 2Gi }
            limits: { cpu: "2", memory: 2Gi }
          volumeMounts:
            - { name: results, mountPath: /results }
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: sortie-results
