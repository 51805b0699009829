# server/dog/transfer: local frames, features and their PCA basis, one test file per source file.
trajlib_test(dog_transfer_tests
  SOURCES local_frame_test.cc local_feature_test.cc pca_basis_test.cc feature_match_test.cc
    library_transfer_test.cc topological_search_test.cc
  LIBS trajlib_dog_transfer)
# Transfer algorithm 2: foot check, swept volume and clearance, the matcher; behaviour
# modification and the swept-volume cache.
trajlib_test(dog_transfer_alg2_tests
  SOURCES foot_check_test.cc swept_volume_test.cc algorithm2_match_test.cc
    behaviour_modification_test.cc swept_volume_cache_test.cc
  LIBS trajlib_dog_transfer)
