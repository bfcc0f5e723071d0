# Writes tests/data/nuscenes_mini/v1.0-mini/*.json from the nuScenes v1.0 schema
# (https://www.nuscenes.org/nuscenes#data-format), independent of occloop's writer.
import json, math, os
out = os.path.join(os.path.dirname(os.path.abspath(__file__)), 'v1.0-mini') + '/'
def tok(prefix, i=0):  # 32 hex digits
    s = (prefix + '%04x' % i)
    return (s + '0' * 32)[:32] if len(s) < 32 else s[:32]
Q90 = [math.sqrt(0.5), 0.0, 0.0, math.sqrt(0.5)]   # yaw +90 deg
T0 = 1532402927647951
log = [{"token": tok("1a0f"), "logfile": "n015-2018-07-24-11-22-45+0800", "vehicle": "n015", "date_captured": "2018-07-24", "location": "singapore-onenorth"}]
mp = [{"category": "semantic_prior", "token": tok("3a9e"), "filename": "maps/53992ee3023e5494b90c316c183be829.png", "log_tokens": [log[0]["token"]]}]
sensor = [{"token": tok("5e01"), "channel": "CAM_FRONT", "modality": "camera"},
          {"token": tok("5e02"), "channel": "LIDAR_TOP", "modality": "lidar"},
          {"token": tok("5e03"), "channel": "RADAR_FRONT", "modality": "radar"}]
calib = [{"token": tok("ca01"), "sensor_token": tok("5e01"), "translation": [1.70079118954, 0.0159456324149, 1.51095763913],
          "rotation": [0.4998015430569128, -0.5030316162024876, 0.4997798114386805, -0.49737083824542755],
          "camera_intrinsic": [[1266.417203046554, 0.0, 816.2670197447984], [0.0, 1266.417203046554, 491.50706579294757], [0.0, 0.0, 1.0]]},
         {"token": tok("ca02"), "sensor_token": tok("5e02"), "translation": [0.943713, 0.0, 1.84023],
          "rotation": [math.sqrt(0.5), 0.0, 0.0, -math.sqrt(0.5)], "camera_intrinsic": []},
         {"token": tok("ca03"), "sensor_token": tok("5e03"), "translation": [3.412, 0.0, 0.5],
          "rotation": [0.9999984769132877, 0.0, 0.0, 0.0017453283658983088], "camera_intrinsic": []}]
N = 7
samples, sd, ego = [], [], []
def lidar_xy(k): return (100.0, 200.0 + 2.5 * k) if k < 6 else (97.0, 215.0)
for k in range(N):
    samples.append({"token": tok("5a3b", k), "timestamp": T0 + 500000 * k, "prev": tok("5a3b", k - 1) if k else "",
                    "next": tok("5a3b", k + 1) if k + 1 < N else "", "scene_token": tok("5c01")})
cam_chain, lidar_chain = [], []
for k in range(N):
    ts = T0 + 500000 * k
    x, y = lidar_xy(k)
    ego.append({"token": tok("e9a2", k), "timestamp": ts, "rotation": Q90, "translation": [x, y, 0.0]})
    lidar_chain.append({"token": tok("d1a2", k), "sample_token": tok("5a3b", k), "ego_pose_token": tok("e9a2", k),
                        "calibrated_sensor_token": tok("ca02"), "timestamp": ts, "fileformat": "pcd", "is_key_frame": True,
                        "height": 0, "width": 0, "filename": "samples/LIDAR_TOP/n015-2018-07-24-11-22-45+0800__LIDAR_TOP__%d.pcd.bin" % ts})
    # The camera fires 12 ms later; its ego pose drifts sideways (x east = ego right here) by 0.1 m per keyframe,
    # so a reader that took the camera's pose would get a different trajectory.
    ego.append({"token": tok("e9c1", k), "timestamp": ts + 12000, "rotation": Q90, "translation": [x + 0.1 * k, y + 0.06, 0.0]})
    cam_chain.append({"token": tok("dc01", k), "sample_token": tok("5a3b", k), "ego_pose_token": tok("e9c1", k),
                      "calibrated_sensor_token": tok("ca01"), "timestamp": ts + 12000, "fileformat": "jpg", "is_key_frame": True,
                      "height": 900, "width": 1600, "filename": "samples/CAM_FRONT/n015-2018-07-24-11-22-45+0800__CAM_FRONT__%d.jpg" % (ts + 12000)})
    if k == 0:
        # A sweep between keyframes 0 and 1 (belongs to sample 1), with a pose far away.
        ego.append({"token": tok("e9c5"), "timestamp": ts + 262000, "rotation": [1.0, 0.0, 0.0, 0.0], "translation": [0.0, 0.0, 0.0]})
        cam_chain.append({"token": tok("dc05"), "sample_token": tok("5a3b", 1), "ego_pose_token": tok("e9c5"),
                          "calibrated_sensor_token": tok("ca01"), "timestamp": ts + 262000, "fileformat": "jpg", "is_key_frame": False,
                          "height": 900, "width": 1600, "filename": "sweeps/CAM_FRONT/n015-2018-07-24-11-22-45+0800__CAM_FRONT__%d.jpg" % (ts + 262000)})
for chain in (cam_chain, lidar_chain):
    for i, r in enumerate(chain):
        r["prev"] = chain[i - 1]["token"] if i else ""
        r["next"] = chain[i + 1]["token"] if i + 1 < len(chain) else ""
    sd += chain
ego.append({"token": tok("e9f1"), "timestamp": T0 + 3000, "rotation": Q90, "translation": [100.0, 200.0, 0.0]})
sd.append({"token": tok("d3a1"), "sample_token": tok("5a3b", 0), "ego_pose_token": tok("e9f1"), "calibrated_sensor_token": tok("ca03"),
           "timestamp": T0 + 3000, "fileformat": "pcd", "is_key_frame": True, "height": 0, "width": 0,
           "filename": "samples/RADAR_FRONT/n015-2018-07-24-11-22-45+0800__RADAR_FRONT__%d.pcd" % (T0 + 3000), "prev": "", "next": ""})
scene = [{"token": tok("5c01"), "log_token": log[0]["token"], "nbr_samples": N, "first_sample_token": tok("5a3b", 0),
          "last_sample_token": tok("5a3b", N - 1), "name": "scene-0061", "description": "Parked car ahead, pedestrian on the right, turn left"}]
category = [{"token": tok("c0a1"), "name": "vehicle.car", "description": "Vehicle designed primarily for personal use."},
            {"token": tok("c0a2"), "name": "human.pedestrian.adult", "description": "Adult subcategory."},
            {"token": tok("c0a3"), "name": "movable_object.barrier", "description": "Temporary road barrier."}]
attribute = [{"token": tok("a77a", 1), "name": "vehicle.parked", "description": "Vehicle is stationary."},
             {"token": tok("a77a", 2), "name": "pedestrian.standing", "description": "The human is standing."}]
visibility = [{"description": "visibility of whole object is between 0 and 40%", "token": "1", "level": "v0-40"},
              {"description": "visibility of whole object is between 40 and 60%", "token": "2", "level": "v40-60"},
              {"description": "visibility of whole object is between 60 and 80%", "token": "3", "level": "v60-80"},
              {"description": "visibility of whole object is between 80 and 100%", "token": "4", "level": "v80-100"}]
# Car A at (100, 210) heading north, annotated in samples 0, 1, 2 and 4 (next skips sample 3).
ann = []
car_samples = [0, 1, 2, 4]
for i, k in enumerate(car_samples):
    ann.append({"token": tok("a0ca", k), "sample_token": tok("5a3b", k), "instance_token": tok("1c01"), "visibility_token": "4",
                "attribute_tokens": [tok("a77a", 1)], "translation": [100.0, 210.0, 1.0], "size": [1.9, 4.5, 1.6], "rotation": Q90,
                "prev": tok("a0ca", car_samples[i - 1]) if i else "", "next": tok("a0ca", car_samples[i + 1]) if i + 1 < len(car_samples) else "",
                "num_lidar_pts": 120, "num_radar_pts": 3})
ann.append({"token": tok("a0b0"), "sample_token": tok("5a3b", 0), "instance_token": tok("1c02"), "visibility_token": "3",
            "attribute_tokens": [tok("a77a", 2)], "translation": [103.0, 205.0, 0.9], "size": [0.6, 0.7, 1.75], "rotation": [1.0, 0.0, 0.0, 0.0],
            "prev": "", "next": "", "num_lidar_pts": 14, "num_radar_pts": 0})
ann.append({"token": tok("a0c0"), "sample_token": tok("5a3b", 0), "instance_token": tok("1c03"), "visibility_token": "2",
            "attribute_tokens": [], "translation": [98.0, 206.0, 0.5], "size": [0.5, 2.0, 1.0], "rotation": Q90,
            "prev": "", "next": "", "num_lidar_pts": 5, "num_radar_pts": 0})
instance = [{"token": tok("1c01"), "category_token": tok("c0a1"), "nbr_annotations": 4, "first_annotation_token": tok("a0ca", 0), "last_annotation_token": tok("a0ca", 4)},
            {"token": tok("1c02"), "category_token": tok("c0a2"), "nbr_annotations": 1, "first_annotation_token": tok("a0b0"), "last_annotation_token": tok("a0b0")},
            {"token": tok("1c03"), "category_token": tok("c0a3"), "nbr_annotations": 1, "first_annotation_token": tok("a0c0"), "last_annotation_token": tok("a0c0")}]
for name, rows in [("log", log), ("map", mp), ("sensor", sensor), ("calibrated_sensor", calib), ("sample", samples),
                   ("sample_data", sd), ("ego_pose", ego), ("scene", scene), ("category", category), ("attribute", attribute),
                   ("visibility", visibility), ("instance", instance), ("sample_annotation", ann)]:
    with open(out + name + ".json", "w") as f:
        json.dump(rows, f, indent=0)
        f.write("\n")

