# The installed program and the Debian package (test_install.sh).
add_test(NAME Install.InstalledSandpileRunsAndTheDebPackageHoldsIt
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_install.sh ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/work)
set_tests_properties(Install.InstalledSandpileRunsAndTheDebPackageHoldsIt PROPERTIES LABELS install TIMEOUT 600)
