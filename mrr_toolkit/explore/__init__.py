"""Design-space exploration: which arm to bolt together from the catalog for a job.

``spec`` (the design space and the task, checked) -> ``space`` (candidates, enumerated or
sampled) -> ``evaluate`` (assemble, screening bound, loads, constraints; in workers) ->
``journal`` (finished candidates on disk, for resuming) -> ``pareto`` (front, ranking) ->
``run`` (orchestration: screen, certify the front's best, verify the best K) -> ``page``
(candidates.csv, explore.json, front.png, explore.html). The work runs on
:mod:`mrr_toolkit.executor` (local processes, or a Dask cluster).
"""
