"""Runs of learners on scenarios and what is made of them: one run or a sweep with resumable results
(`runner`), their tables and plots (`report`), the searches over runs that tune the loss (`tune_loss`) and the
learners' hyperparameters (`tune_learners`), and the learner specs tuned under each loss (`learner_specs`,
shipped as `learners.yaml`)."""
