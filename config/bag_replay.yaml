# bag_replay: publishes a rosbag2 (mcap or sqlite3) with its recorded timing, as `ros2 bag play` does.
bag_replay:
  ros__parameters:
    bag: ""                 # a rosbag2 folder, or its .mcap / .db3 file
    rate: 1.0               # playback speed factor
    loop: false
    topics: [""]            # topics to play; empty: all
    clock: false            # publish the bag's time on /clock
