losses:
  thesis:
    digest: f2e2c128d2e5eb6c
    learners:
      adadelta:
        spec: adadelta:lr=2.01181
        best_value: 0.8813181025228126
        defaults_value: 0.8797632104729528
        held_out:
          tuned: 0.8896702003936302
          defaults: 0.8885498076578995
          frozen: 0.8832358874575059
        trials: 12
      adagrad:
        spec: adagrad:lr=0.0242002
        best_value: 0.8793881955627124
        defaults_value: 0.8762469881314486
        held_out:
          tuned: 0.8853942342100555
          defaults: 0.8883830515297908
          frozen: 0.8832358874575059
        trials: 12
      adagrad-reset:
        spec: adagrad-reset:lr=0.00275735,delta=0.00533492,v=6
        best_value: 0.8815397581559014
        defaults_value: 0.8762469881314486
        held_out:
          tuned: 0.8867262778075983
          defaults: 0.8883830515297908
          frozen: 0.8832358874575059
        trials: 12
      adam:
        spec: adam:lr=0.00269778
        best_value: 0.8814475159539571
        defaults_value: 0.8791245676030298
        held_out:
          tuned: 0.8867388918709369
          defaults: 0.8850107726486551
          frozen: 0.8832358874575059
        trials: 12
      cocob:
        spec: cocob:alpha=59.4919
        best_value: 0.8817564263135922
        defaults_value: 0.8792314516610007
        held_out:
          tuned: 0.8865870907139024
          defaults: 0.8870186378004413
          frozen: 0.8832358874575059
        trials: 12
      drift-reset:
        spec: drift-reset:lr=0.00191261
        best_value: 0.8792112706506828
        defaults_value: 0.877391386354148
        held_out:
          tuned: 0.8845879853283234
          defaults: 0.8901315083199139
          frozen: 0.8832358874575059
        trials: 12
      partial:
        spec: partial:lr=0.00191261
        best_value: 0.8769257320928013
        defaults_value: 0.8692797384743842
        held_out:
          tuned: 0.8840146865867476
          defaults: 0.8837236834257768
          frozen: 0.8832358874575059
        trials: 12
      rmsprop:
        spec: rmsprop:lr=0.000516921
        best_value: 0.8802003488996243
        defaults_value: 0.8740561892407706
        held_out:
          tuned: 0.8852901160016698
          defaults: 0.8865592980258842
          frozen: 0.8832358874575059
        trials: 12
      sgd:
        spec: sgd:lr=0.000516921
        best_value: 0.8571506083378063
        defaults_value: 0.5737842339118507
        held_out:
          tuned: 0.7972584764716407
          defaults: 0.6355262047474205
          frozen: 0.8832358874575059
        trials: 12
      vsgd:
        spec: vsgd:lr_max=23.43
        best_value: 0.6428183932724996
        defaults_value: 0.6136516967853523
        held_out:
          tuned: 0.6982752654022782
          defaults: 0.6640242142303333
          frozen: 0.8832358874575059
        trials: 12
  tuned:
    digest: 2fdfc20a8032b6f6
    learners:
      adadelta:
        spec: adadelta:lr=4.32237
        best_value: 0.8913773259974952
        defaults_value: 0.8854440865986759
        held_out:
          tuned: 0.8878403187809387
          defaults: 0.8892678922884237
          frozen: 0.8832358874575059
        trials: 12
      adagrad:
        spec: adagrad:lr=0.037
        best_value: 0.8918967689509155
        defaults_value: 0.8918967689509155
        held_out:
          tuned: 0.8881643704896524
          defaults: 0.8881643704896524
          frozen: 0.8832358874575059
        trials: 12
      adagrad-reset:
        spec: adagrad-reset:lr=0.037,delta=0.002,v=10
        best_value: 0.8918967689509155
        defaults_value: 0.8918967689509155
        held_out:
          tuned: 0.8881643704896524
          defaults: 0.8881643704896524
          frozen: 0.8832358874575059
        trials: 12
      adam:
        spec: adam:lr=0.00432237
        best_value: 0.8858520829605774
        defaults_value: 0.8820335704061549
        held_out:
          tuned: 0.8885126960696605
          defaults: 0.8864607562473907
          frozen: 0.8832358874575059
        trials: 12
      cocob:
        spec: cocob:alpha=45.2541
        best_value: 0.8909472326593905
        defaults_value: 0.8838705194727738
        held_out:
          tuned: 0.8907532355221566
          defaults: 0.8851346245601479
          frozen: 0.8832358874575059
        trials: 12
      drift-reset:
        spec: drift-reset:lr=0.016744
        best_value: 0.8846333944653187
        defaults_value: 0.884382432754816
        held_out:
          tuned: 0.8895013568318723
          defaults: 0.8886784681219062
          frozen: 0.8832358874575059
        trials: 12
      partial:
        spec: partial:lr=0.0502108
        best_value: 0.8900682143496154
        defaults_value: 0.8872223340490248
        held_out:
          tuned: 0.8877310192640304
          defaults: 0.8830101911492814
          frozen: 0.8832358874575059
        trials: 12
      rmsprop:
        spec: rmsprop:lr=0.00452541
        best_value: 0.8923510765193535
        defaults_value: 0.8826984180234986
        held_out:
          tuned: 0.8874876841414684
          defaults: 0.8828727485537067
          frozen: 0.8832358874575059
        trials: 12
      sgd:
        spec: sgd:lr=0.000516921
        best_value: 0.8286909554482018
        defaults_value: 0.7190133968509572
        held_out:
          tuned: 0.8819330306554541
          defaults: 0.7719984195145226
          frozen: 0.8832358874575059
        trials: 12
      vsgd:
        spec: vsgd:lr_max=0.65406
        best_value: 0.6512533473489593
        defaults_value: 0.639497167054333
        held_out:
          tuned: 0.7619422750044731
          defaults: 0.78262837716944
          frozen: 0.8832358874575059
        trials: 12
provenance:
  method: 'cqp-env tune-learners: one Optuna TPE search per learner and loss over the learner''s rate (adagrad-reset:
    lr, delta, v) in [default/30, default·30], log; the same budget for all'
  command: cqp-env tune-learners --scenario scenarios/training/drives_switch.yaml --scenario scenarios/training/drives_drift.yaml
    --loss thesis --loss tuned --trials 12 --workers 2 --choose 10-13 --score 20-23 --out results/tune-learners
  trials: 12
  scenarios:
  - scenarios/training/drives_switch.yaml
  - scenarios/training/drives_drift.yaml
  choose:
  - 10
  - 11
  - 12
  - 13
  held_out:
  - 20
  - 21
  - 22
  - 23
  written: '2026-12-15T10:27:51Z'
