"""The experiment configs shipped with the package (``crawl train worm_ppo`` finds
``worm_ppo.yaml`` here, ``crawl_agents.config.find_config``). A regular package, so that an
editable install finds it as a wheel does."""
