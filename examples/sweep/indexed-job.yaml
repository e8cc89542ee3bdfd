# A phs sweep as a Kubernetes indexed Job: each pod runs one shard (its completion index), and
# the shards concatenated in index order are the table one machine would write. The image is
# any image with the phs binary and the model; the runs land on a shared volume.
#
#   kubectl apply -f examples/sweep/indexed-job.yaml
#   cat /results/runs-{0..3}.csv > runs.csv
#
# (phs-cli/tests/it/sweep.rs runs the command below for every index and checks exactly that.)
apiVersion: batch/v1
kind: Job
metadata:
  name: phs-sweep
spec:
  completions: 4
  parallelism: 4
  completionMode: Indexed
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: phs
          image: phs:latest
          command: ["sh", "-c"]
          args:
            - phs sweep examples/models/energy_tank_a.toml --t-end 1.0 --grid ctrl.energy_limit=2:1:6 --grid ctrl.power_limit=1,2,4 --metric ctrl.law.E_tot:max --metric ctrl.law.P_c:max --shard "$JOB_COMPLETION_INDEX/4" --out "/results/runs-$JOB_COMPLETION_INDEX.csv"
          volumeMounts:
            - name: results
              mountPath: /results
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: phs-results
