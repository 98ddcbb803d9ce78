# Every test carries exactly one of four labels, so that a loop picks the kind it needs
# (README.md, "Tests"):
#   unit     fast tests of one piece: the whole label runs in seconds (ctest -L unit)
#   physics  engine runs checked against physics: Chung & Ooi, energy, rolling, determinism,
#            restarts, the silo run
#   twin     the diagnosis twin experiments on the tiny silo (minutes each)
#   service  the server, its processes, HTTP, the browser page and the install
# A test's label is its suite's (the name before the first '.', without a parameterised
# instantiation's "Prefix/"), as listed here; a suite not listed takes its executable's LABEL
# (granary_test_suite in tests/CMakeLists.txt). A test with neither fails
# Tests.EveryTestCarriesOneOfTheFourLabels.
set(GRANARY_TEST_LABELS unit physics twin service)

set(GRANARY_unit_SUITES
    # test_dem
    BlockChunks ClosestPointOnTriangle ClumpShape ContactHistory ContactLanes ContactLaw ContactMaterial
    CheckpointFormat ContactWalls ForceLanes HugePageArray Insertion LaneSplit MeshWall NeighborList NeighborListCloud SiloMesh
    StlReader ThreadGovernor VtkWriter YieldingBarrier
    # the study format and the diagnosis's decisions on a synthetic engine
    BadStudy StudyCost StudyFiles StudyMatrix StudyPayload StudyValidation TimeStepCheck CandidateEffects CompareWithMeasured
    LocalRunCache ScaleTransfer BedPorosity
    DiagnosisLogic DiagnosisFigures DiagnosisStages
    DiagnosisSequential DiagnosisPower
    # test_server's tests of one piece without a database or a socket
    Authorization Eta RequestReader ServerConfig Sha256)
set(GRANARY_physics_SUITES
    ChungOoiTest1 ChungOoiTest2 ChungOoiTest3 ChungOoiTest4 ChungOoiTest5 ChungOoiTest7 ElasticBounce
    RollingResistance Determinism KernelWidths Restart RunTeam RunTeamOnThreads ManyThreads RigidClumps SettledBed SiloRun OutletCounter)
set(GRANARY_twin_SUITES DiagnosisTwin ParticleShape)
set(GRANARY_service_SUITES)

# GRANARY_LABEL_OF_<suite> for every suite listed; a suite under two labels is an error.
foreach(label IN LISTS GRANARY_TEST_LABELS)
  foreach(suite IN LISTS GRANARY_${label}_SUITES)
    if(DEFINED GRANARY_LABEL_OF_${suite})
      message(FATAL_ERROR "tests/test_labels.cmake: suite ${suite} is listed under ${GRANARY_LABEL_OF_${suite}} and ${label}")
    endif()
    set(GRANARY_LABEL_OF_${suite} ${label})
  endforeach()
endforeach()
