# The default experiment: the virtual lab's data (generated on first run into data/lab) through the
# pipeline. `make reproduce-paper` runs this config.
seed: 0
lab:
  out_dir: ../data/lab
  mocap: {subjects: 2, sessions: 2, objects: 57, rate_hz: 480}
  contactpose: {participants: 50, objects: 25}
  icub: {demonstrations: 8}
  cups: {objects: 16, samples: 413}
ingest:
  sources:
    - {kind: c3d, name: S1_session1, path: ../data/lab/mocap/S1_session1.c3d, subject: S1, session: 1,
       segmentation: {kind: table, path: ../data/lab/mocap/S1_session1_trials.csv}}
    - {kind: c3d, name: S1_session2, path: ../data/lab/mocap/S1_session2.c3d, subject: S1, session: 2,
       segmentation: {kind: table, path: ../data/lab/mocap/S1_session2_trials.csv}}
    - {kind: c3d, name: S2_session1, path: ../data/lab/mocap/S2_session1.c3d, subject: S2, session: 1,
       segmentation: {kind: table, path: ../data/lab/mocap/S2_session1_trials.csv}}
    - {kind: c3d, name: S2_session2, path: ../data/lab/mocap/S2_session2.c3d, subject: S2, session: 2,
       segmentation: {kind: table, path: ../data/lab/mocap/S2_session2_trials.csv}}
    - {kind: contactpose, name: contactpose, path: ../data/lab/contactpose,
       index: ../data/lab/contactpose/datapoints.json}
    - {kind: icub_grasp, name: icub_demonstrations, path: ../data/lab/icub, subject: icub, rate_hz: 10}
fit:
  layout: lab27
  reference_label: reference_flat
  calibration: {frames: 90}
  executor: {kind: joblib, workers: 2}
taxonomy:
  per_subject: true   # one taxonomy per subject, as the eigenspaces paper builds them
  frames_per_movement: 20
  window: closing
  joints: inner     # the eigenspaces paper's 24 inner-hand DoFs: the fit's wrist angles are left out
  truth: lab        # score the eigenspaces against the lab's grasp types and family dimensions
decompose:
  methods: [pca, ica, nmf, nmfsc, kmeans]
  components: 5
  postures: {selection: final, joints: inner}   # the contactpose paper's hand joints, no wrist
  keypoints: {selection: final}                 # the contactpose paper itself: the ContactPose hands' keypoint angles
  temporal: {subject: icub, primitives: 3, clusters: 7}
  multimodal: {path: ../data/lab/cups/multimodal.parquet}
  executor: {kind: joblib, workers: 2}          # the multimodal sweep: one job per method, the longest first
map:
  # shadow, allegro, leap: MuJoCo Menagerie models ($MENAGERIE_ROOT, else the mujoco-menagerie package);
  # icub and rbo3 (an approximation) are built by graspflow
  hands: [shadow, allegro, leap, icub, rbo3]
  methods: [joint, position, vector]
simulate:
  # the kinaesthetic paper's Table I: each hand grasps the kinaesthetic paper's eight objects, preshaped by the cuboid policy with
  # k = 3, 2, 1 primitives and by enveloping alone
  hands: [shadow, allegro, leap, icub, rbo3]
  # the contactpose paper's Fig. 7: mean + PC1 + PC2 of the ContactPose PCA (map's robot_synergy_grasps) on its
  # banana, wooden block and lemon; the RBO Hand 3 through the paper's normalisation to 90 degrees
  synergy_grasps: {hands: [rbo3, shadow, allegro, leap]}
  # the Allegro's and the iCub's k = 2 cuboid grasp at four frictions, three jittered approaches each
  sweeps: {hands: [allegro, icub], objects: [cuboid], friction: [0.3, 0.6, 0.9, 1.2]}
  executor: {kind: joblib, workers: 2}   # trials are independent: both cores (1.6x over one here)
report:
  # the real recordings' run (make reproduce-paper runs configs/real_recordings.yaml first when ../shared is there)
  real_recordings: ../runs/real_recordings
