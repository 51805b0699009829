# server/dog/transfer: local frames, features and their PCA basis, one test file per source file.
trajlib_test(dog_transfer_tests
  SOURCES local_frame_test.cc local_feature_test.cc pca_basis_test.cc feature_match_test.cc
    library_transfer_test.cc topological_search_test.cc
  LIBS trajlib_dog_transfer)
