"""The style tables (styles.json, districts.json) and MJCF modules (modules/*.xml) of the simulated
worlds, installed as the package data selfhelp_env.assets (see README.md here and
selfhelp_env.world.styles.assets_dir)."""
