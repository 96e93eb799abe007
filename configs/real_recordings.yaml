# Ingest the real recordings that sit beside the project in ../shared (not part of the repository).
# Run from the project root:  graspflow run configs/real_recordings.yaml
ingest:
  sources:
    - kind: qualisys_tsv
      path: ../../shared/data/dfki_qualisys/recording.tsv
      subject: dfki
      object: pillow
    - kind: contactpose
      path: ../../shared/data/contactpose
      index: ../../shared/data/contactpose/datapoints.json
    - kind: icub_grasp
      path: ../../shared/data/icub_grasp/iCubGraspDataset
fit:
  layout: dfki_qualisys13
  reference_label: null
  # Marker placement on this hand is unknown (no protocol): looser offset priors than the lab's.
  calibration: {frames: 40, offset_prior_mm: [10, 3, 3]}
decompose:
  methods: [pca, ica]             # the contactpose paper on the ContactPose hands (few: 3 grasps)
  components: 3
  postures: {source: keypoint_angles}
  temporal: {subject: icub, primitives: 3, clusters: 7}   # the kinaesthetic paper on the iCub Grasp Dataset
