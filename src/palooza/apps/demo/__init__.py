"""``palooza demo``: an embedded shot and the job that runs every tool on it."""
