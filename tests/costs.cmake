# Seconds the suite's longest tests take (ctest --preset release on a 2-core machine), as COST:
# where a build has no earlier run's times (Testing/Temporary/CTestCostData.txt, as in a clean
# clone on CI), ctest starts these first, so that no long test starts last and runs alone. Only
# their order matters; a test named here and gone is passed over. The GUI's tests and the package
# test carry theirs where they are added (ui/CMakeLists.txt, CMakeLists.txt).
set_tests_properties(cli_test.LearningCli PROPERTIES COST 300)
set_tests_properties(EstimationCli.GroundTruthEstimateAndEvaluate PROPERTIES COST 250)
set_tests_properties(VolumeTraining.TheNetworkLearnsToReadTheVolumeFromTheDetections
                     VolumeTraining.SoftTargetsAndABorrowedTowerLearnTheVolumeToo
                     PROPERTIES COST 60)
set_tests_properties(RosFaults.AMasterThatDiesMidPourAndComesBackDoesNotDisturbIt
                     RosBackend.PoursThroughBaxtersTopicsAgainstTheSimulatedNode
                     PROPERTIES COST 55)
set_tests_properties(BenchCli.PoursReportTheirBudgetAndTrainAStopModel
                     calibration_test.SimulatedPairs PROPERTIES COST 50)
set_tests_properties(BenchCli.SoakPoursInOneEngineAndLeavesNoFileOpen
                     PourCli.ReadBetweenTheStepsAMidBinTargetIsNotCutShort PROPERTIES COST 40)
set_tests_properties(RosFaults.AClockThatJumpsBackStopsThePourUprightAndKeepsTheRecordingInTimeOrder
                     RosBackend.AColourOnlyRigPoursModelFreeOverTheColourTopicsAlone
                     RosFaults.AThermalCameraThatStallsStopsThePourUprightAndNamesTheTopic
                     Engine.PoursTheTargetInClosedLoopAndRecordsThePour
                     PROPERTIES COST 30)
set_tests_properties(PerceptionCli.LocateAndLabelASimulatedPour
                     RosFaults.ARobotThatFaultsMidPourEndsThePourAndSaysHowTheCupWasLeft
                     Engine.ARobotThatStopsAnsweringStopsThePourAndIsTurnedUprightWhenBack
                     BenchCli.LatencyReportsPercentilesAndStages
                     DetectorTraining.TheLossFallsAndTheNetworkFindsTheLiquid
                     perception_test.Locate calibration_test.Board
                     PROPERTIES COST 20)
# A pour over ROS runs at the simulated rig's real time and waits on its clock for about half of
# its wall time: two at once left a core idle (perf), and a third test beside one fills it. One at
# a time, then, and the suite runs three tests at once on two cores (CMakePresets.json). The GUI's
# ROS pour takes the same lock (ui/CMakeLists.txt).
set_tests_properties(RosConformance.BaxterAndTheCameraTopicsKeepTheContractsWithNothingBehindThem
                     RosBackend.PoursThroughBaxtersTopicsAgainstTheSimulatedNode
                     RosBackend.AColourOnlyRigPoursModelFreeOverTheColourTopicsAlone
                     RosFaults.AThermalCameraThatStallsStopsThePourUprightAndNamesTheTopic
                     RosFaults.ARobotThatFaultsMidPourEndsThePourAndSaysHowTheCupWasLeft
                     RosFaults.AClockThatJumpsBackStopsThePourUprightAndKeepsTheRecordingInTimeOrder
                     RosFaults.AMasterThatDiesMidPourAndComesBackDoesNotDisturbIt
                     PROPERTIES RESOURCE_LOCK ros_rig)
