# trajlib_dog_transfer: transfer of LittleDog steps and behaviours to new terrain (thesis ch. 4):
# local frames and heightmap features, their PCA basis.
# May depend on: trajlib_dog, trajlib_records (Status), Eigen. No DDS, no SQLite, no MuJoCo.
add_library(trajlib_dog_transfer STATIC
  basis_record.cc
  basis_record.h
  default_basis.cc
  default_basis.h
  feature_match.cc
  feature_match.h
  library_transfer.cc
  library_transfer.h
  local_feature.cc
  local_feature.h
  local_frame.cc
  local_frame.h
  pca_basis.cc
  pca_basis.h
  topological_search.cc
  topological_search.h
  # Algorithm 2 (4.5.1): foot check, swept volume and clearance, the matcher.
  algorithm2_match.cc
  algorithm2_match.h
  foot_check.cc
  foot_check.h
  swept_volume.cc
  swept_volume.h
  # Algorithm 2's behaviour modification and the swept-volume cache of modified steps.
  behaviour_modification.cc
  behaviour_modification.h
  swept_samples.h
  swept_volume_cache.cc
  swept_volume_cache.h
)
target_link_libraries(trajlib_dog_transfer PUBLIC trajlib_dog trajlib_records Eigen3::Eigen)
trajlib_warnings(trajlib_dog_transfer)
