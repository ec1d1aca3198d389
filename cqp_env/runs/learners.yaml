losses:
  thesis:
    digest: f2e2c128d2e5eb6c
    learners:
      adadelta:
        spec: adadelta:lr=0.594919
        best_value: 0.853599324566112
        defaults_value: 0.8533062116061312
        held_out:
          tuned: 0.8539627914951988
          defaults: 0.8556422511480885
          frozen: 0.8512753548637204
        trials: 12
      adagrad:
        spec: adagrad:lr=0.0515714
        best_value: 0.852857308999821
        defaults_value: 0.8502412327786725
        held_out:
          tuned: 0.8541334093755591
          defaults: 0.8534588775571061
          frozen: 0.8512753548637204
        trials: 12
      adagrad-reset:
        spec: adagrad-reset:lr=0.058779,delta=0.0314889,v=4
        best_value: 0.8548158659867596
        defaults_value: 0.8502412327786725
        held_out:
          tuned: 0.858955492932546
          defaults: 0.8534588775571061
          frozen: 0.8512753548637204
        trials: 12
      adam:
        spec: adam:lr=0.001
        best_value: 0.8533048920498598
        defaults_value: 0.8533048920498598
        held_out:
          tuned: 0.8535517459891453
          defaults: 0.8535517459891453
          frozen: 0.8512753548637204
        trials: 12
      cocob:
        spec: cocob:alpha=269.778
        best_value: 0.8531212649847917
        defaults_value: 0.8516847378779747
        held_out:
          tuned: 0.8539780223057195
          defaults: 0.8555247211785054
          frozen: 0.8512753548637204
        trials: 12
      drift-reset:
        spec: drift-reset:lr=0.016744
        best_value: 0.853888299934395
        defaults_value: 0.8518655618178566
        held_out:
          tuned: 0.8537196725711218
          defaults: 0.8540996302260392
          frozen: 0.8512753548637204
        trials: 12
      partial:
        spec: partial:lr=0.00191261
        best_value: 0.8520510824834496
        defaults_value: 0.846205112721417
        held_out:
          tuned: 0.8513556465080216
          defaults: 0.8520059715512613
          frozen: 0.8512753548637204
        trials: 12
      rmsprop:
        spec: rmsprop:lr=0.000516921
        best_value: 0.8533492351046699
        defaults_value: 0.8475969240174153
        held_out:
          tuned: 0.8536037827279775
          defaults: 0.8517535560923242
          frozen: 0.8512753548637204
        trials: 12
      sgd:
        spec: sgd:lr=0.000516921
        best_value: 0.7778362482853223
        defaults_value: null
        held_out:
          tuned: 0.7743104610246317
          defaults: 0.5798261316872427
          frozen: 0.8512753548637204
        trials: 12
      vsgd:
        spec: vsgd:lr_max=0.0516921
        best_value: 0.6733810311922228
        defaults_value: 0.6418602835927714
        held_out:
          tuned: 0.6065173629748912
          defaults: 0.6239102403530745
          frozen: 0.8512753548637204
        trials: 12
  tuned:
    digest: 2fdfc20a8032b6f6
    learners:
      adadelta:
        spec: adadelta:lr=0.594919
        best_value: 0.8551324178445756
        defaults_value: 0.8538167456909406
        held_out:
          tuned: 0.8560255114212442
          defaults: 0.858302402039721
          frozen: 0.8512753548637204
        trials: 12
      adagrad:
        spec: adagrad:lr=0.016744
        best_value: 0.855816343114451
        defaults_value: 0.8552368342577682
        held_out:
          tuned: 0.8574180756843801
          defaults: 0.8583889932605714
          frozen: 0.8512753548637204
        trials: 12
      adagrad-reset:
        spec: adagrad-reset:lr=0.016744,delta=0.0137038,v=17
        best_value: 0.8563769756068468
        defaults_value: 0.8552368342577682
        held_out:
          tuned: 0.8586303825967675
          defaults: 0.8583889932605714
          frozen: 0.8512753548637204
        trials: 12
      adam:
        spec: adam:lr=0.00135705
        best_value: 0.8550537066857518
        defaults_value: 0.8549276107830858
        held_out:
          tuned: 0.8551842309298027
          defaults: 0.8536289139380927
          frozen: 0.8512753548637204
        trials: 12
      cocob:
        spec: cocob:alpha=59.4919
        best_value: 0.8569213932128587
        defaults_value: 0.8549368178565038
        held_out:
          tuned: 0.8561891960398401
          defaults: 0.8563534472475697
          frozen: 0.8512753548637204
        trials: 12
      drift-reset:
        spec: drift-reset:lr=0.016744
        best_value: 0.8564389202003936
        defaults_value: 0.8543961352657006
        held_out:
          tuned: 0.8580146344009066
          defaults: 0.8542934931711099
          frozen: 0.8512753548637204
        trials: 12
      partial:
        spec: partial:lr=0.0515714
        best_value: 0.8545232077891095
        defaults_value: 0.8536834854177849
        held_out:
          tuned: 0.8556991560803959
          defaults: 0.8567439389872965
          frozen: 0.8512753548637204
        trials: 12
      rmsprop:
        spec: rmsprop:lr=0.000516921
        best_value: 0.8550150220671557
        defaults_value: 0.8508279731019264
        held_out:
          tuned: 0.8544309283115644
          defaults: 0.8491536351165981
          frozen: 0.8512753548637204
        trials: 12
      sgd:
        spec: sgd:lr=0.000516921
        best_value: 0.8086078159479931
        defaults_value: 0.7363454702689807
        held_out:
          tuned: 0.7916999314128943
          defaults: 0.618176604341862
          frozen: 0.8512753548637204
        trials: 12
      vsgd:
        spec: vsgd:lr_max=0.65406
        best_value: 0.7674893093576668
        defaults_value: 0.741548816126916
        held_out:
          tuned: 0.6343634594739667
          defaults: 0.6220321390230811
          frozen: 0.8512753548637204
        trials: 12
provenance:
  method: 'cqp-env tune-learners: one Optuna TPE search per learner and loss over the learner''s rate (adagrad-reset:
    lr, delta, v) in [default/30, default·30], log; the same budget for all'
  command: cqp-env tune-learners --scenario scenarios/training/drives_switch.yaml --scenario scenarios/training/drives_drift.yaml
    --loss thesis --loss tuned --trials 12 --out /work/scratch/tune/tune-learners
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
  written: '2026-12-24T18:32:06Z'
