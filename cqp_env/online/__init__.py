"""The online-learning layer: a scenario's frames as CRF problems, one after another (`source_problems`,
`scenario_frames`), the Gymnasium environment `SegmentationStream` over them (`env`) and the key of a run's
result (`run_key`). Above the scenarios, below the oracle, the wrappers and the runs."""
