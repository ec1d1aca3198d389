alpha: [7.646214520257434, 6.409864125789399, 3.0744496354394406, 6.668460324004473, 6.397825542820776, 0.12580334588827297,
  0.0]
lam: [4.871232652735522, 1.5833757313413581, 1.077714361057395, 1.5148255297649298, 0.0007191376006483452, 4.495759041049949,
  0.0]
lam_laser: 2.0
reg: 0.013723184135058493
reg_share: window
provenance:
  method: 'cqp-env tune-loss: Optuna 5.1.0 TPE (multivariate, constant liar, seed 0) over α and λ of six classes,
    reg, reg_share and adagrad-reset''s lr, delta, v; λ_l as in Table 4.1 (inert under the CQP)'
  objective: mean prequential accuracy over all frames adagrad-reset reaches, over scenarios × run seeds
  command: cqp-env tune-loss --scenario scenarios/training/drives_switch.yaml --scenario scenarios/training/drives_drift.yaml
    --out results/tune-loss/tuned.yaml --trials 400 --workers 2 --choose 10-13 --score 20-23 --timeout 4300
  written: '2026-12-15T08:29:57Z'
  scenarios: [scenarios/training/drives_switch.yaml, scenarios/training/drives_drift.yaml]
  choose:
    run_seeds: [10, 11, 12, 13]
    world_seeds:
      training_drives_switch:
      - [1100, 1101, 1102]
      - [1110, 1111, 1112]
      - [1120, 1121, 1122]
      - [1130, 1131, 1132]
      training_drives_drift:
      - [1100, 1101, 1102]
      - [1110, 1111, 1112]
      - [1120, 1121, 1122]
      - [1130, 1131, 1132]
  held_out:
    run_seeds: [20, 21, 22, 23]
    world_seeds:
      training_drives_switch:
      - [1200, 1201, 1202]
      - [1210, 1211, 1212]
      - [1220, 1221, 1222]
      - [1230, 1231, 1232]
      training_drives_drift:
      - [1200, 1201, 1202]
      - [1210, 1211, 1212]
      - [1220, 1221, 1222]
      - [1230, 1231, 1232]
  trials: {complete: 109, failed: 0}
  best_trial: 28
  best_value: 0.8911370772946859
  thesis_value: 0.8762469881314486
  held_out_score: {tuned: 0.8867075058149938, thesis: 0.8883830515297908, frozen: 0.8832358874575059}
  learner: adagrad-reset:lr=0.0418843,delta=0.000235872,v=19
  space:
    alpha: [0.0, 10.0]
    lam: [0.0, 5.0]
    reg: [0.001, 10.0]
    lr: [0.003, 0.5]
    delta: [0.0001, 0.05]
    v: [2, 30]
    reg_share: [step, window, seen]
