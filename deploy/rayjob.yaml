# A KubeRay RayJob that runs the full study (or a sweep) on a Ray cluster it creates, then tears it down.
# The image is deploy/Dockerfile's; push it where the cluster can pull it and set it below (twice).
# kubectl apply -f deploy/rayjob.yaml; kubectl logs -f job/lrm-nav-study (the submitter's log);
# the results are written under /home/ray/lrm_nav/out on the head: copy them out with kubectl cp, or
# point --out at a mounted volume.
apiVersion: ray.io/v1
kind: RayJob
metadata:
  name: lrm-nav-study
spec:
  entrypoint: >-
    python -m lrm_nav.study --engine ray --address auto --out out/sweep
    --set mppi_controller.sigma_w=0.1,0.2,0.3 --set field_sim.crowd.attentive_fraction=0.0,0.5,1.0
  shutdownAfterJobFinishes: true
  ttlSecondsAfterFinished: 3600
  rayClusterSpec:
    rayVersion: "2.60.0"
    headGroupSpec:
      rayStartParams:
        num-cpus: "0"            # the head schedules; the runs go to the workers
      template:
        spec:
          containers:
            - name: ray-head
              image: registry.example.org/lrm_nav-study:latest
              resources:
                requests: {cpu: "1", memory: 4Gi}
                limits: {cpu: "2", memory: 8Gi}
    workerGroupSpecs:
      - groupName: runs
        replicas: 8
        minReplicas: 8
        maxReplicas: 8
        rayStartParams: {}
        template:
          spec:
            containers:
              - name: ray-worker
                image: registry.example.org/lrm_nav-study:latest
                resources:             # one run per CPU, about 0.5 GiB each
                  requests: {cpu: "16", memory: 16Gi}
                  limits: {cpu: "16", memory: 16Gi}
