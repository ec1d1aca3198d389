"""The bottom layer, what every other part shares: the seven classes and Θ's layout (`classes`), the CRF's
data (`problem`: FrameProblem and Solution), atomic files (`storage`), scores and intervals (`metrics`) and
process helpers (`workers`). It imports nothing else of cqp_env."""
