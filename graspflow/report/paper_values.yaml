# Every paper number the report compares, with where it is in the paper and the artifact value set
# beside it. The papers' texts have no page breaks: `location` gives the section, table or figure.
#
# An entry: paper (its key), location, quantity, unit, ours (the artifact: stage, table, column, how rows reduce
# to one number, a scale into the paper's unit, a `where` row filter shared by its values), and values
# (each a `where` row filter added to the shared one, a value, and optionally its own column). `reduce` is one of first, max, min, mean, median, sum, count, nunique.

- id: eigenspaces_postures
  paper: eigenspaces
  location: Sec. 2 (data set)
  quantity: postures per subject (2 sessions x 57 movements x 20 frames)
  unit: ""
  decimals: 0
  ours: {stage: taxonomy, table: assignments, column: frame, reduce: count}
  values:
    - {label: first subject (ED), where: {subject: S1}, value: 2280}
    - {label: second subject (VB), where: {subject: S2}, value: 2280}

- id: eigenspaces_named_types
  paper: eigenspaces
  location: Sec. 4.1
  quantity: distinct taxonomy entries the eigenspaces resemble
  unit: ""
  decimals: 0
  ours: {stage: taxonomy, table: eigenspaces, column: taxonomy_label, reduce: nunique}
  values:
    - {label: first subject (ED), where: {subject: S1}, value: 5}
    - {label: second subject (VB), where: {subject: S2}, value: 8}

- id: contactpose_variance
  paper: contactpose
  location: Sec. III-C, Fig. 2
  quantity: cumulative variance explained by the first PCs
  unit: "%"
  decimals: 1
  ours: {stage: decompose, table: keypoint_pca_variance, column: cumulative_variance_ratio, reduce: first, scale: 100}
  values:
    - {label: PC1, where: {component: 1}, value: 41}
    - {label: PC1 + PC2, where: {component: 2}, value: 62}

- id: contactpose_postures
  paper: contactpose
  location: Sec. III-C
  quantity: hand postures decomposed
  unit: ""
  decimals: 0
  ours: {stage: fit, table: keypoint_angles, column: frame, reduce: count}
  values:
    - {label: ContactPose hands, where: {}, value: 1947}

- id: kinaesthetic_rmse
  paper: kinaesthetic
  location: Sec. II-B, Fig. 3(b)
  quantity: largest RMS error over trials and joints, in % of the largest joint value of all trials
  unit: "%"
  decimals: 1
  ours: {stage: decompose, table: temporal_rmse, column: rmse_percent, reduce: max}
  values:
    - {label: 2 primitives, where: {primitives: 2}, value: 11.6}
    - {label: 3 primitives, where: {primitives: 3}, value: 9.5}

# Table I of the kinaesthetic paper, on the iCub. The table's text is garbled in the paper's text; the rows below are
# the cells whose object, row and value could be read unambiguously, cross-checked with the paper's
# Sec. III-C (receiver, markers, cylinder, cuboid and handle 4 to 3; mouse 2; glass and CD case low).
- id: kinaesthetic_table1_grades
  paper: kinaesthetic
  location: Sec. III-C, Table I
  quantity: grade of stability (Table II scale, 0-4)
  unit: ""
  decimals: 1
  # the Table I grid's trials (not the sweeps'), averaged over the approach's jitter samples
  ours: {stage: simulate, table: grasps, column: grade, reduce: mean, where: {sweep: ""}}
  values:
    - {label: cuboid k=3, where: {hand: icub, object: cuboid, mode: policy, k: 3}, value: 4}
    - {label: cuboid k=2, where: {hand: icub, object: cuboid, mode: policy, k: 2}, value: 4}
    - {label: cylinder k=3, where: {hand: icub, object: cylinder, mode: policy, k: 3}, value: 4}
    - {label: cylinder k=2, where: {hand: icub, object: cylinder, mode: policy, k: 2}, value: 4}
    - {label: cylinder k=1, where: {hand: icub, object: cylinder, mode: policy, k: 1}, value: 3}
    - {label: cylinder enveloping only, where: {hand: icub, object: cylinder, mode: enveloping}, value: 2}
    - {label: receiver k=3, where: {hand: icub, object: telephone_receiver, mode: policy, k: 3}, value: 4}
    - {label: receiver k=2, where: {hand: icub, object: telephone_receiver, mode: policy, k: 2}, value: 4}
    - {label: receiver k=1, where: {hand: icub, object: telephone_receiver, mode: policy, k: 1}, value: 2}
    - {label: receiver enveloping only, where: {hand: icub, object: telephone_receiver, mode: enveloping}, value: 2}
    - {label: CD case k=3, where: {hand: icub, object: cd_case, mode: policy, k: 3}, value: 1}
    - {label: CD case k=2, where: {hand: icub, object: cd_case, mode: policy, k: 2}, value: 1}
    - {label: CD case k=1, where: {hand: icub, object: cd_case, mode: policy, k: 1}, value: 1}
    - {label: CD case enveloping only, where: {hand: icub, object: cd_case, mode: enveloping}, value: 1}
    - {label: markers k=3, where: {hand: icub, object: bundled_markers, mode: policy, k: 3}, value: 4}
    - {label: markers k=2, where: {hand: icub, object: bundled_markers, mode: policy, k: 2}, value: 3}
    - {label: mouse k=3, where: {hand: icub, object: mouse, mode: policy, k: 3}, value: 2}
    - {label: mouse k=2, where: {hand: icub, object: mouse, mode: policy, k: 2}, value: 2}
    - {label: mouse enveloping only, where: {hand: icub, object: mouse, mode: enveloping}, value: 0}
    - {label: glass k=3, where: {hand: icub, object: drinking_glass, mode: policy, k: 3}, value: 0}
    - {label: handle k=3, where: {hand: icub, object: fencing_handle, mode: policy, k: 3}, value: 3}
    - {label: handle enveloping only, where: {hand: icub, object: fencing_handle, mode: enveloping}, value: 3}

- id: multimodal_table1_train
  paper: multimodal
  location: Sec. 4, Table 1a (training objects)
  quantity: NMSE of the reconstruction (x 1e-3)
  unit: "x 1e-3"
  decimals: 1
  ours: {stage: decompose, table: multimodal_table1, column: nmse_train, reduce: first, scale: 1000}
  values:
    - {label: kmeans 50, where: {method: kmeans, components: "50"}, value: 75.7}
    - {label: kmeans 100, where: {method: kmeans, components: "100"}, value: 49.4}
    - {label: kmeans 150, where: {method: kmeans, components: "150"}, value: 31.7}
    - {label: kmeans 200, where: {method: kmeans, components: "200"}, value: 18.3}
    - {label: kmeans 250, where: {method: kmeans, components: "250"}, value: 10.8}
    - {label: kmeans all, where: {method: kmeans, components: "all"}, value: 0.0}
    - {label: pca 50, where: {method: pca, components: "50"}, value: 39.1}
    - {label: pca 100, where: {method: pca, components: "100"}, value: 20.4}
    - {label: pca 150, where: {method: pca, components: "150"}, value: 11.7}
    - {label: pca 200, where: {method: pca, components: "200"}, value: 6.4}
    - {label: pca 250, where: {method: pca, components: "250"}, value: 2.8}
    - {label: pca all, where: {method: pca, components: "all"}, value: 0.0}
    - {label: nmf 50, where: {method: nmf, components: "50"}, value: 52.1}
    - {label: nmf 100, where: {method: nmf, components: "100"}, value: 31.1}
    - {label: nmf 150, where: {method: nmf, components: "150"}, value: 20.2}
    - {label: nmf 200, where: {method: nmf, components: "200"}, value: 12.1}
    - {label: nmf 250, where: {method: nmf, components: "250"}, value: 7.8}
    - {label: nmf all, where: {method: nmf, components: "all"}, value: 2.5}
    - {label: nmfsc 50, where: {method: nmfsc, components: "50"}, value: 55.9}
    - {label: nmfsc 100, where: {method: nmfsc, components: "100"}, value: 32.5}
    - {label: nmfsc 150, where: {method: nmfsc, components: "150"}, value: 20.4}
    - {label: nmfsc 200, where: {method: nmfsc, components: "200"}, value: 11.5}
    - {label: nmfsc 250, where: {method: nmfsc, components: "250"}, value: 7.1}
    - {label: nmfsc all, where: {method: nmfsc, components: "all"}, value: 1.8}

- id: multimodal_table1_test
  paper: multimodal
  location: Sec. 4, Table 1b (test objects)
  quantity: NMSE of the reconstruction (x 1e-3)
  unit: "x 1e-3"
  decimals: 1
  ours: {stage: decompose, table: multimodal_table1, column: nmse_test, reduce: first, scale: 1000}
  values:
    - {label: kmeans 50, where: {method: kmeans, components: "50"}, value: 163.2}
    - {label: kmeans 100, where: {method: kmeans, components: "100"}, value: 167.6}
    - {label: kmeans 150, where: {method: kmeans, components: "150"}, value: 165.5}
    - {label: kmeans 200, where: {method: kmeans, components: "200"}, value: 176.0}
    - {label: kmeans 250, where: {method: kmeans, components: "250"}, value: 174.1}
    - {label: kmeans all, where: {method: kmeans, components: "all"}, value: 179.0}
    - {label: pca 50, where: {method: pca, components: "50"}, value: 91.7}
    - {label: pca 100, where: {method: pca, components: "100"}, value: 80.3}
    - {label: pca 150, where: {method: pca, components: "150"}, value: 74.2}
    - {label: pca 200, where: {method: pca, components: "200"}, value: 70.8}
    - {label: pca 250, where: {method: pca, components: "250"}, value: 68.0}
    - {label: pca all, where: {method: pca, components: "all"}, value: 65.6}
    - {label: nmf 50, where: {method: nmf, components: "50"}, value: 107.1}
    - {label: nmf 100, where: {method: nmf, components: "100"}, value: 97.8}
    - {label: nmf 150, where: {method: nmf, components: "150"}, value: 94.7}
    - {label: nmf 200, where: {method: nmf, components: "200"}, value: 95.1}
    - {label: nmf 250, where: {method: nmf, components: "250"}, value: 94.9}
    - {label: nmf all, where: {method: nmf, components: "all"}, value: 98.2}
    - {label: nmfsc 50, where: {method: nmfsc, components: "50"}, value: 111.0}
    - {label: nmfsc 100, where: {method: nmfsc, components: "100"}, value: 104.3}
    - {label: nmfsc 150, where: {method: nmfsc, components: "150"}, value: 102.3}
    - {label: nmfsc 200, where: {method: nmfsc, components: "200"}, value: 102.2}
    - {label: nmfsc 250, where: {method: nmfsc, components: "250"}, value: 99.1}
    - {label: nmfsc all, where: {method: nmfsc, components: "all"}, value: 102.4}

- id: multimodal_table2_nmse_all_train
  paper: multimodal
  location: Sec. 4, Table 2 (AM, training objects)
  quantity: NMSE of all modalities (x 1e-3)
  unit: "x 1e-3"
  decimals: 1
  ours: {stage: decompose, table: multimodal_table2, column: nmse_all_train, reduce: first, scale: 1000}
  values:
    - {label: kmeans 150, where: {method: kmeans, components: "150"}, value: 37.3}
    - {label: kmeans 250, where: {method: kmeans, components: "250"}, value: 13.2}
    - {label: pca 150, where: {method: pca, components: "150"}, value: 25.2}
    - {label: pca 250, where: {method: pca, components: "250"}, value: 5.5}
    - {label: nmf 150, where: {method: nmf, components: "150"}, value: 35.4}
    - {label: nmf 250, where: {method: nmf, components: "250"}, value: 11.4}
    - {label: nmfsc 150, where: {method: nmfsc, components: "150"}, value: 25.7}
    - {label: nmfsc 250, where: {method: nmfsc, components: "250"}, value: 8.8}

- id: multimodal_table2_nmse_measured_train
  paper: multimodal
  location: Sec. 4, Table 2 (MM, training objects)
  quantity: NMSE of the predicted modalities (x 1e-3)
  unit: "x 1e-3"
  decimals: 1
  ours: {stage: decompose, table: multimodal_table2, column: nmse_measured_train, reduce: first, scale: 1000}
  values:
    - {label: kmeans 150, where: {method: kmeans, components: "150"}, value: 63.4}
    - {label: kmeans 250, where: {method: kmeans, components: "250"}, value: 23.4}
    - {label: pca 150, where: {method: pca, components: "150"}, value: 61.5}
    - {label: pca 250, where: {method: pca, components: "250"}, value: 13.8}
    - {label: nmf 150, where: {method: nmf, components: "150"}, value: 78.2}
    - {label: nmf 250, where: {method: nmf, components: "250"}, value: 23.7}
    - {label: nmfsc 150, where: {method: nmfsc, components: "150"}, value: 48.2}
    - {label: nmfsc 250, where: {method: nmfsc, components: "250"}, value: 17.0}

- id: multimodal_table2_contact_error_px_train
  paper: multimodal
  location: Sec. 4, Table 2 (E_m, training objects)
  quantity: contact-centroid error
  unit: "px"
  decimals: 2
  ours: {stage: decompose, table: multimodal_table2, column: contact_error_px_train, reduce: first}
  values:
    - {label: kmeans 150, where: {method: kmeans, components: "150"}, value: 1.79}
    - {label: kmeans 250, where: {method: kmeans, components: "250"}, value: 0.76}
    - {label: pca 150, where: {method: pca, components: "150"}, value: 1.13}
    - {label: pca 250, where: {method: pca, components: "250"}, value: 0.21}
    - {label: nmf 150, where: {method: nmf, components: "150"}, value: 2.64}
    - {label: nmf 250, where: {method: nmf, components: "250"}, value: 0.76}
    - {label: nmfsc 150, where: {method: nmfsc, components: "150"}, value: 1.5}
    - {label: nmfsc 250, where: {method: nmfsc, components: "250"}, value: 0.56}

- id: multimodal_table2_fingertip_error_mm_train
  paper: multimodal
  location: Sec. 4, Table 2 (E_t, training objects)
  quantity: fingertip error
  unit: "mm"
  decimals: 1
  ours: {stage: decompose, table: multimodal_table2, column: fingertip_error_mm_train, reduce: first}
  values:
    - {label: kmeans 150, where: {method: kmeans, components: "150"}, value: 6.2}
    - {label: kmeans 250, where: {method: kmeans, components: "250"}, value: 2.5}
    - {label: pca 150, where: {method: pca, components: "150"}, value: 8.1}
    - {label: pca 250, where: {method: pca, components: "250"}, value: 3.2}
    - {label: nmf 150, where: {method: nmf, components: "150"}, value: 9.1}
    - {label: nmf 250, where: {method: nmf, components: "250"}, value: 3.9}
    - {label: nmfsc 150, where: {method: nmfsc, components: "150"}, value: 13.6}
    - {label: nmfsc 250, where: {method: nmfsc, components: "250"}, value: 4.7}

- id: multimodal_table2_nmse_all_test
  paper: multimodal
  location: Sec. 4, Table 2 (AM, test objects)
  quantity: NMSE of all modalities (x 1e-3)
  unit: "x 1e-3"
  decimals: 1
  ours: {stage: decompose, table: multimodal_table2, column: nmse_all_test, reduce: first, scale: 1000}
  values:
    - {label: kmeans 150, where: {method: kmeans, components: "150"}, value: 195}
    - {label: kmeans 250, where: {method: kmeans, components: "250"}, value: 228}
    - {label: pca 150, where: {method: pca, components: "150"}, value: 162}
    - {label: pca 250, where: {method: pca, components: "250"}, value: 158}
    - {label: nmf 150, where: {method: nmf, components: "150"}, value: 207}
    - {label: nmf 250, where: {method: nmf, components: "250"}, value: 161}
    - {label: nmfsc 150, where: {method: nmfsc, components: "150"}, value: 151}
    - {label: nmfsc 250, where: {method: nmfsc, components: "250"}, value: 139}

- id: multimodal_table2_nmse_measured_test
  paper: multimodal
  location: Sec. 4, Table 2 (MM, test objects)
  quantity: NMSE of the predicted modalities (x 1e-3)
  unit: "x 1e-3"
  decimals: 1
  ours: {stage: decompose, table: multimodal_table2, column: nmse_measured_test, reduce: first, scale: 1000}
  values:
    - {label: kmeans 150, where: {method: kmeans, components: "150"}, value: 293}
    - {label: kmeans 250, where: {method: kmeans, components: "250"}, value: 354}
    - {label: pca 150, where: {method: pca, components: "150"}, value: 340}
    - {label: pca 250, where: {method: pca, components: "250"}, value: 337}
    - {label: nmf 150, where: {method: nmf, components: "150"}, value: 455}
    - {label: nmf 250, where: {method: nmf, components: "250"}, value: 309}
    - {label: nmfsc 150, where: {method: nmfsc, components: "150"}, value: 258}
    - {label: nmfsc 250, where: {method: nmfsc, components: "250"}, value: 233}

- id: multimodal_table2_contact_error_px_test
  paper: multimodal
  location: Sec. 4, Table 2 (E_m, test objects)
  quantity: contact-centroid error
  unit: "px"
  decimals: 2
  ours: {stage: decompose, table: multimodal_table2, column: contact_error_px_test, reduce: first}
  values:
    - {label: kmeans 150, where: {method: kmeans, components: "150"}, value: 5.3}
    - {label: kmeans 250, where: {method: kmeans, components: "250"}, value: 5.8}
    - {label: pca 150, where: {method: pca, components: "150"}, value: 8.7}
    - {label: pca 250, where: {method: pca, components: "250"}, value: 7.8}
    - {label: nmf 150, where: {method: nmf, components: "150"}, value: 13.2}
    - {label: nmf 250, where: {method: nmf, components: "250"}, value: 10.2}
    - {label: nmfsc 150, where: {method: nmfsc, components: "150"}, value: 5.5}
    - {label: nmfsc 250, where: {method: nmfsc, components: "250"}, value: 5.3}

- id: multimodal_table2_fingertip_error_mm_test
  paper: multimodal
  location: Sec. 4, Table 2 (E_t, test objects)
  quantity: fingertip error
  unit: "mm"
  decimals: 1
  ours: {stage: decompose, table: multimodal_table2, column: fingertip_error_mm_test, reduce: first}
  values:
    - {label: kmeans 150, where: {method: kmeans, components: "150"}, value: 21.8}
    - {label: kmeans 250, where: {method: kmeans, components: "250"}, value: 23.1}
    - {label: pca 150, where: {method: pca, components: "150"}, value: 27.3}
    - {label: pca 250, where: {method: pca, components: "250"}, value: 25.5}
    - {label: nmf 150, where: {method: nmf, components: "150"}, value: 31.6}
    - {label: nmf 250, where: {method: nmf, components: "250"}, value: 25.9}
    - {label: nmfsc 150, where: {method: nmfsc, components: "150"}, value: 52.0}
    - {label: nmfsc 250, where: {method: nmfsc, components: "250"}, value: 33.2}
