"""A1 benchmark: carrot planner update time and the CAN plugin + emulated base real-time factor.

The measurement lives with the plugin (live_bt_a1.bench) so it can run on a robot's computer
without the repository; this script is its entry in benchmarks/.
"""

from live_bt_a1.bench import main

if __name__ == "__main__":
    main()
