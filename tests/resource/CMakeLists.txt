# Resource tests: peak memory stays bounded over long runs. Each case runs hcc on a model
# at two run lengths (10x apart) and asserts the long run's peak RSS is below
# ratio x the short run's + slack (rss_growth.cc). Memory is asserted, never time.
add_executable(rss_growth rss_growth.cc)
hcc_warnings(rss_growth)

# The long run may use 1.5x the short run's peak plus 4 MiB (allocator and stream
# buffers): growth proportional to the run's length (10x) is far beyond that.
set(HCC_RSS_RATIO 1.5)
set(HCC_RSS_SLACK_MB 4)
set(HCC_RESOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR})

# hcc_rss_test(NAME MODEL SHORT_UNTIL LONG_UNTIL [hcc run options...])
function(hcc_rss_test name model short long)
  set(skip)
  if(HCC_SANITIZE)
    set(skip --skip "RSS is meaningless under ASan (shadow memory, quarantine); run in the normal build")
  endif()
  add_test(NAME resource/${name}
           COMMAND rss_growth ${skip} --ratio ${HCC_RSS_RATIO} --slack-mb ${HCC_RSS_SLACK_MB}
                   $<TARGET_FILE:hcc> ${HCC_RESOURCE_DIR}/${model}
                   -- run --until ${short} ${ARGN} --out /dev/null
                   -- run --until ${long} ${ARGN} --out /dev/null)
  set_tests_properties(resource/${name} PROPERTIES LABELS resource TIMEOUT 300
                       SKIP_RETURN_CODE 77)
endfunction()

# 1e5 vs 1e6 output rows.
hcc_rss_test(million_rows million_rows.hcc 1e4 1e5 --dt 0.1)
# 1e4 vs 1e5 instants (waits in a loop of method calls).
hcc_rss_test(wait_loop_instants wait_loop.hcc 1000 10000 --dt 100)
# 100 vs 1000 events under `always new z in {...}`.
hcc_rss_test(new_in_always_events new_in_always.hcc 10 100 --dt 1)

# 20 vs 200 s of a patrolling Marsokhod on a bilinear grid (bench/models/fleet): every cell
# edge brings a new mode (about 7 a second), so the mode cache is full and evicting from
# the short run on; without eviction the long run's peak was 9x the short run's.
hcc_rss_test(rover_grid_modes ../../bench/models/fleet/one_dem.hcc 20 200 --dt 1)

# 100 vs 1000 s of a patrolling Marsokhod (about 70 vs 710 commands): each command leaves
# a CmdID checker behind (rovers/marsokhod.hcc, Register), which sleeps (docs/semantics.md,
# "Dormant agents"); before they slept, the long run's peak was 2x the short run's (every
# instant's and interval's caches held every checker).
hcc_rss_test(marsokhod_command_checkers ../../bench/models/fleet/fleet_1.hcc 100 1000 --dt 10)
