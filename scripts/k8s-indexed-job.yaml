# Runs a suite as a Kubernetes Indexed Job: one shard per completion index.
#
#   kubectl apply -f scripts/k8s-indexed-job.yaml
#   kubectl wait --for=condition=complete job/occloop-default --timeout=4h
#   # then, in any pod with the volume mounted:
#   occloop merge /runs/default/shard-* --out /runs/default/merged
#
# Each pod runs `occloop run SUITE --shard $JOB_COMPLETION_INDEX/<completions>
# --resume`, so a retried pod continues where its shard stopped. Results go to
# a ReadWriteMany volume (claim "occloop-runs"); the network and expert-log
# cache /runs/default/.cache is shared (writes are atomic). Keep
# `completions` and SHARD_COUNT equal. The image needs occloop built in it
# (Debian 12 with scripts/install-deps.sh, then `make build`).
apiVersion: batch/v1
kind: Job
metadata:
  name: occloop-default
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimitPerIndex: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: occloop
          image: occloop:latest
          workingDir: /src/occloop
          env:
            - name: SUMO_HOME
              value: /usr/share/sumo
            - name: SHARD_COUNT
              value: "8"
            - name: SUITE
              value: scenarios/suites/default.yaml
            - name: PLANNER
              value: expert
          command: ["/bin/bash", "-c"]
          args:
            - >-
              build/apps/occloop run "$SUITE" --planner "$PLANNER" -j 4
              --shard "$JOB_COMPLETION_INDEX/$SHARD_COUNT"
              --out "/runs/default/shard-$JOB_COMPLETION_INDEX"
              --cache /runs/default/.cache --resume
          resources:
            requests:
              cpu: "4"
              memory: 8Gi
          volumeMounts:
            - name: runs
              mountPath: /runs
      volumes:
        - name: runs
          persistentVolumeClaim:
            claimName: occloop-runs
