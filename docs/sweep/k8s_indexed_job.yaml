# One clonk sweep shard per pod of an indexed Job (docs/sweep/README.md).
# kubectl apply -f docs/sweep/k8s_indexed_job.yaml
# kubectl wait --for=condition=complete job/clonk-sweep --timeout=24h
apiVersion: batch/v1
kind: Job
metadata:
  name: clonk-sweep
spec:
  completionMode: Indexed        # pods get JOB_COMPLETION_INDEX = 0 .. completions-1
  completions: 8                 # N shards; must match "/8" below
  parallelism: 8
  backoffLimitPerIndex: 2        # retry one shard without restarting the others
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: clonk:latest    # an image with the clonk binary and the models
          workingDir: /data
          env:
            - name: RAYON_NUM_THREADS
              value: "4"
          resources:
            requests: { cpu: "4", memory: 4Gi }
            limits: { cpu: "4", memory: 4Gi }
          command: ["/bin/sh", "-c"]
          args:
            - >-
              clonk sweep models/clunk_rig_case2.toml
              --over mesh.lash=2:10:5
              --over release.T1=-161,-196,-229,-263,-297,-335
              --metric solution_type --metric effective_pp_accel
              --shard "${JOB_COMPLETION_INDEX}/8"
              --out /data/out
          volumeMounts:
            - name: data
              mountPath: /data
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: clonk-sweep-data   # ReadWriteMany: all pods write their shard here
