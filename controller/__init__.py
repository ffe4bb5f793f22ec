"""The EtherCAT master and the motion controller it runs (``python -m controller``).

In the bus cycle, every 1 ms:

* :mod:`controller.master`: the master runtime: bring-up over the mailbox, the bus
  cycle and its working counter, the CiA 402 enabling sequence, pacing, run control;
* :mod:`controller.laws`: the control laws (IDC, RIDC, DSTC, NSC, yours) and observers;
* :mod:`controller.references`: the references the laws track (joint trajectories,
  the Cartesian cases by inverse kinematics, excitation trajectories);
* :mod:`controller.model`: the controller's dynamic model (nominal or identified).

Before and after a run, offline:

* :mod:`controller.identification`: designing excitations, identifying the model;
* :mod:`controller.experiments`: what to run, and the master's own scores of a run.
"""
