# Tests of skeleton/ (no torch, no GL). One executable per unit.
t2m_add_test(npy_test SOURCES npy_test.cpp LIBS skeleton)
t2m_add_test(quaternion_test SOURCES quaternion_test.cpp LIBS skeleton)
t2m_add_test(kinematics_test SOURCES kinematics_test.cpp LIBS skeleton)
t2m_add_test(features_test SOURCES features_test.cpp LIBS skeleton)
t2m_add_test(mirror_test SOURCES mirror_test.cpp LIBS skeleton)
t2m_add_test(bvh_test SOURCES bvh_test.cpp LIBS skeleton)
t2m_add_test(rig_map_test SOURCES rig_map_test.cpp LIBS skeleton)
t2m_add_test(bvh_writer_test SOURCES bvh_writer_test.cpp LIBS skeleton)
