name: train_parking_lot_pedestrians
type: parking_lot
description: >
  Parking-lot-like slow traffic: a tight 45 m grid of aisles at 6 m/s with
  sidewalks, rows of parked cars between the aisles, many pedestrians and
  cars looking for a space; the ego loops through the aisles.
seed: 55
duration_s: 24
network:
  generate: {kind: grid, x_number: 4, y_number: 3, length_m: 45, lanes: 1, speed_mps: 6, sidewalks: true}
ego:
  route: [A0B0, B0C0, C0D0, D0D1, D1C1, C1B1, B1A1, A1A2, A2B2]
  depart_s: 30
  depart_pos_m: 3
  depart_speed_mps: 4
demand:
  vehicles_per_hour: 1300
  class_mix: {passenger: 0.8, delivery: 0.1, motorcycle: 0.05, bicycle: 0.05}
  near_ego: 0.6
  pedestrians_per_hour: 1800
  vehicles:
    - {id: searcher, route: [A0B0, B0C0, C0D0, D0D1, D1C1, C1B1], depart_s: 30, depart_pos_m: 18, depart_speed_mps: 4}
events:
  # The car ahead crawls along looking for a space.
  - {t_s: 1.0, kind: speed_change, vehicle: searcher, speed_mps: 3.5, decel_mps2: 1.0, duration_s: 14}
# Parked cars (perpendicular bays, 2.8 m apart) in rows just behind the
# sidewalks of the blocks the ego passes; some bays are empty.
props:
  - {id: bay0, class: car, x: 8.5, y: -8.5, yaw_deg: 90}
  - {id: bay1, class: car, x: 11.3, y: -8.5, yaw_deg: 90}
  - {id: bay2, class: car, x: 14.1, y: -8.5, yaw_deg: 90}
  - {id: bay3, class: car, x: 19.7, y: -8.5, yaw_deg: 90}
  - {id: bay4, class: car, x: 22.5, y: -8.5, yaw_deg: 90}
  - {id: bay5, class: car, x: 28.1, y: -8.5, yaw_deg: 90}
  - {id: bay6, class: truck, x: 36.5, y: -8.5, yaw_deg: 90, length_m: 5.5, width_m: 2.1, height_m: 2.4}
  - {id: bay7, class: car, x: 53.5, y: -8.5, yaw_deg: 90}
  - {id: bay8, class: car, x: 56.3, y: -8.5, yaw_deg: 90}
  - {id: bay9, class: car, x: 59.1, y: -8.5, yaw_deg: 90}
  - {id: bay10, class: car, x: 67.5, y: -8.5, yaw_deg: 90}
  - {id: bay11, class: car, x: 73.1, y: -8.5, yaw_deg: 90}
  - {id: bay12, class: car, x: 75.9, y: -8.5, yaw_deg: 90}
  - {id: bay13, class: car, x: 101.3, y: -8.5, yaw_deg: 90}
  - {id: bay14, class: car, x: 104.1, y: -8.5, yaw_deg: 90}
  - {id: bay15, class: car, x: 106.9, y: -8.5, yaw_deg: 90}
  - {id: bay16, class: car, x: 109.7, y: -8.5, yaw_deg: 90}
  - {id: bay17, class: car, x: 115.3, y: -8.5, yaw_deg: 90}
  - {id: bay18, class: car, x: 118.1, y: -8.5, yaw_deg: 90}
  - {id: bay19, class: car, x: 123.7, y: -8.5, yaw_deg: 90}
  - {id: bay20, class: car, x: 126.5, y: -8.5, yaw_deg: 90}
  - {id: bay21, class: car, x: 11.3, y: 8.5, yaw_deg: 90}
  - {id: bay22, class: car, x: 14.1, y: 8.5, yaw_deg: 90}
  - {id: bay23, class: car, x: 16.9, y: 8.5, yaw_deg: 90}
  - {id: bay24, class: car, x: 19.7, y: 8.5, yaw_deg: 90}
  - {id: bay25, class: car, x: 22.5, y: 8.5, yaw_deg: 90}
  - {id: bay26, class: car, x: 25.3, y: 8.5, yaw_deg: 90}
  - {id: bay27, class: car, x: 28.1, y: 8.5, yaw_deg: 90}
  - {id: bay28, class: car, x: 30.9, y: 8.5, yaw_deg: 90}
  - {id: bay29, class: car, x: 33.7, y: 8.5, yaw_deg: 90}
  - {id: bay30, class: car, x: 36.5, y: 8.5, yaw_deg: 90}
  - {id: bay31, class: car, x: 56.3, y: 8.5, yaw_deg: 90}
  - {id: bay32, class: car, x: 61.9, y: 8.5, yaw_deg: 90}
  - {id: bay33, class: car, x: 70.3, y: 8.5, yaw_deg: 90}
  - {id: bay34, class: car, x: 75.9, y: 8.5, yaw_deg: 90}
  - {id: bay35, class: car, x: 81.5, y: 8.5, yaw_deg: 90}
  - {id: bay36, class: car, x: 98.5, y: 8.5, yaw_deg: 90}
  - {id: bay37, class: car, x: 101.3, y: 8.5, yaw_deg: 90}
  - {id: bay38, class: car, x: 104.1, y: 8.5, yaw_deg: 90}
  - {id: bay39, class: truck, x: 106.9, y: 8.5, yaw_deg: 90, length_m: 5.5, width_m: 2.1, height_m: 2.4}
  - {id: bay40, class: car, x: 120.9, y: 8.5, yaw_deg: 90}
  - {id: bay41, class: car, x: 8.5, y: 36.5, yaw_deg: 90}
  - {id: bay42, class: truck, x: 11.3, y: 36.5, yaw_deg: 90, length_m: 5.5, width_m: 2.1, height_m: 2.4}
  - {id: bay43, class: car, x: 14.1, y: 36.5, yaw_deg: 90}
  - {id: bay44, class: car, x: 16.9, y: 36.5, yaw_deg: 90}
  - {id: bay45, class: car, x: 22.5, y: 36.5, yaw_deg: 90}
  - {id: bay46, class: car, x: 25.3, y: 36.5, yaw_deg: 90}
  - {id: bay47, class: car, x: 28.1, y: 36.5, yaw_deg: 90}
  - {id: bay48, class: car, x: 33.7, y: 36.5, yaw_deg: 90}
  - {id: bay49, class: car, x: 59.1, y: 36.5, yaw_deg: 90}
  - {id: bay50, class: car, x: 70.3, y: 36.5, yaw_deg: 90}
  - {id: bay51, class: car, x: 73.1, y: 36.5, yaw_deg: 90}
  - {id: bay52, class: car, x: 81.5, y: 36.5, yaw_deg: 90}
  - {id: bay53, class: truck, x: 101.3, y: 36.5, yaw_deg: 90, length_m: 5.5, width_m: 2.1, height_m: 2.4}
  - {id: bay54, class: car, x: 104.1, y: 36.5, yaw_deg: 90}
  - {id: bay55, class: car, x: 112.5, y: 36.5, yaw_deg: 90}
  - {id: bay56, class: car, x: 115.3, y: 36.5, yaw_deg: 90}
  - {id: bay57, class: car, x: 120.9, y: 36.5, yaw_deg: 90}
  - {id: bay58, class: car, x: 126.5, y: 36.5, yaw_deg: 90}
  - {id: bay59, class: truck, x: 8.5, y: 53.5, yaw_deg: 90, length_m: 5.5, width_m: 2.1, height_m: 2.4}
  - {id: bay60, class: car, x: 11.3, y: 53.5, yaw_deg: 90}
  - {id: bay61, class: car, x: 16.9, y: 53.5, yaw_deg: 90}
  - {id: bay62, class: car, x: 19.7, y: 53.5, yaw_deg: 90}
  - {id: bay63, class: car, x: 22.5, y: 53.5, yaw_deg: 90}
  - {id: bay64, class: truck, x: 28.1, y: 53.5, yaw_deg: 90, length_m: 5.5, width_m: 2.1, height_m: 2.4}
  - {id: bay65, class: car, x: 30.9, y: 53.5, yaw_deg: 90}
  - {id: bay66, class: car, x: 33.7, y: 53.5, yaw_deg: 90}
  - {id: bay67, class: car, x: 53.5, y: 53.5, yaw_deg: 90}
  - {id: bay68, class: truck, x: 67.5, y: 53.5, yaw_deg: 90, length_m: 5.5, width_m: 2.1, height_m: 2.4}
  - {id: bay69, class: truck, x: 70.3, y: 53.5, yaw_deg: 90, length_m: 5.5, width_m: 2.1, height_m: 2.4}
  - {id: bay70, class: truck, x: 73.1, y: 53.5, yaw_deg: 90, length_m: 5.5, width_m: 2.1, height_m: 2.4}
  - {id: bay71, class: car, x: 75.9, y: 53.5, yaw_deg: 90}
  - {id: bay72, class: truck, x: 101.3, y: 53.5, yaw_deg: 90, length_m: 5.5, width_m: 2.1, height_m: 2.4}
  - {id: bay73, class: car, x: 104.1, y: 53.5, yaw_deg: 90}
  - {id: bay74, class: car, x: 106.9, y: 53.5, yaw_deg: 90}
  - {id: bay75, class: truck, x: 112.5, y: 53.5, yaw_deg: 90, length_m: 5.5, width_m: 2.1, height_m: 2.4}
  - {id: bay76, class: car, x: 115.3, y: 53.5, yaw_deg: 90}
  - {id: bay77, class: car, x: 118.1, y: 53.5, yaw_deg: 90}
  - {id: bay78, class: car, x: 120.9, y: 53.5, yaw_deg: 90}
  - {id: bay79, class: truck, x: 123.7, y: 53.5, yaw_deg: 90, length_m: 5.5, width_m: 2.1, height_m: 2.4}
  - {id: bay80, class: car, x: 126.5, y: 53.5, yaw_deg: 90}
  - {id: bay81, class: car, x: 8.5, y: 81.5, yaw_deg: 90}
  - {id: bay82, class: car, x: 19.7, y: 81.5, yaw_deg: 90}
  - {id: bay83, class: truck, x: 25.3, y: 81.5, yaw_deg: 90, length_m: 5.5, width_m: 2.1, height_m: 2.4}
  - {id: bay84, class: car, x: 28.1, y: 81.5, yaw_deg: 90}
  - {id: bay85, class: car, x: 30.9, y: 81.5, yaw_deg: 90}
  - {id: bay86, class: car, x: 36.5, y: 81.5, yaw_deg: 90}
  - {id: bay87, class: truck, x: 53.5, y: 81.5, yaw_deg: 90, length_m: 5.5, width_m: 2.1, height_m: 2.4}
  - {id: bay88, class: car, x: 56.3, y: 81.5, yaw_deg: 90}
  - {id: bay89, class: car, x: 59.1, y: 81.5, yaw_deg: 90}
  - {id: bay90, class: car, x: 70.3, y: 81.5, yaw_deg: 90}
  - {id: bay91, class: car, x: 73.1, y: 81.5, yaw_deg: 90}
  - {id: bay92, class: car, x: 75.9, y: 81.5, yaw_deg: 90}
  - {id: bay93, class: car, x: 78.7, y: 81.5, yaw_deg: 90}
  - {id: bay94, class: car, x: 81.5, y: 81.5, yaw_deg: 90}
  - {id: bay95, class: car, x: 98.5, y: 81.5, yaw_deg: 90}
  - {id: bay96, class: car, x: 101.3, y: 81.5, yaw_deg: 90}
  - {id: bay97, class: car, x: 106.9, y: 81.5, yaw_deg: 90}
  - {id: bay98, class: car, x: 112.5, y: 81.5, yaw_deg: 90}
  - {id: bay99, class: car, x: 115.3, y: 81.5, yaw_deg: 90}
  - {id: bay100, class: car, x: 118.1, y: 81.5, yaw_deg: 90}
  - {id: bay101, class: car, x: 120.9, y: 81.5, yaw_deg: 90}
  - {id: bay102, class: car, x: 123.7, y: 81.5, yaw_deg: 90}
  - {id: bay103, class: car, x: 126.5, y: 81.5, yaw_deg: 90}
  - {id: pay_station, class: others, x: 52.0, y: 22.5, length_m: 1.0, width_m: 0.8, height_m: 1.8}
  - {id: cart_shelter, class: others, x: 112.5, y: 22.5, length_m: 4.0, width_m: 2.0, height_m: 2.2}
  - {id: row_end_barrier, class: barrier, x: 40.5, y: -8.5, yaw_deg: 90, length_m: 2.0, width_m: 0.4}
  - {id: row_end_cone, class: traffic_cone, x: 42.5, y: -6.5}
