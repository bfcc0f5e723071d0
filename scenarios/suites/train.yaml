# The training suite: the situations the shipped PreWorld-small was trained
# on (`occloop gen scenarios/suites/train.yaml` exports its training set).
# The default suite's export (suites/default.yaml) is the held-out
# evaluation set, so nothing here overlaps it or the smoke suite: other
# networks (plain motorway, T-junctions, lane drop and rural road; grids of
# other sizes, lanes and speeds; spider and random nets), situation types
# beyond the default suite's twelve, and seeds >= 10 (five per scenario, no
# two scenarios sharing one). 21 scenarios x 5 seeds = 105 runs of 24-25 s:
# 2,615 s of episode time, 5,335 keyframes (2 Hz, 2 x duration + 1 a run).
# Every run keeps traffic within 30 m of the ego and passes
# `sim_suite_check` (no SUMO warnings); the expert drives all of them
# without a collision.
name: train
scenarios:
  - {file: ../train/highway_cruise.yaml, seeds: [10, 11, 12, 13, 14]}
  - {file: ../train/highway_congestion.yaml, seeds: [15, 17, 18, 19, 115]}
  - {file: ../train/urban_stop_and_go.yaml, seeds: [20, 21, 22, 23, 24]}
  - {file: ../train/t_junction_left_from_minor.yaml, seeds: [25, 26, 27, 28, 29]}
  - {file: ../train/t_junction_left_from_main.yaml, seeds: [30, 31, 32, 33, 34]}
  - {file: ../train/lane_drop_merge.yaml, seeds: [35, 36, 37, 38, 39]}
  - {file: ../train/overtake_parked_bus.yaml, seeds: [40, 41, 42, 43, 44]}
  - {file: ../train/bus_stop_dwell.yaml, seeds: [45, 46, 47, 48, 49]}
  - {file: ../train/construction_left_lane_closed.yaml, seeds: [50, 51, 52, 53, 54]}
  - {file: ../train/parking_lot_pedestrians.yaml, seeds: [55, 56, 57, 58, 59]}
  - {file: ../train/rural_two_lane_trucks.yaml, seeds: [60, 61, 62, 63, 64]}
  - {file: ../train/night_crossings_dense_pedestrians.yaml, seeds: [65, 66, 68, 69, 118]}
  - {file: ../train/bicycle_traffic.yaml, seeds: [70, 71, 72, 73, 74]}
  - {file: ../train/motorcycle_traffic.yaml, seeds: [75, 76, 77, 78, 79]}
  - {file: ../train/spider_left_turns.yaml, seeds: [80, 81, 82, 83, 84]}
  - {file: ../train/spider_ring_cruise.yaml, seeds: [85, 86, 87, 88, 89]}
  - {file: ../train/random_net_signals.yaml, seeds: [90, 91, 92, 93, 94]}
  - {file: ../train/random_net_mixed_pedestrians.yaml, seeds: [95, 96, 97, 98, 99]}
  - {file: ../train/cut_out_stopped_truck.yaml, seeds: [100, 101, 102, 103, 104]}
  - {file: ../train/boulevard_signals.yaml, seeds: [105, 106, 107, 108, 109]}
  - {file: ../train/residential_priority.yaml, seeds: [110, 111, 112, 113, 114]}
