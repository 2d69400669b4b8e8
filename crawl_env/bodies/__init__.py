"""The body layer: batches of simulated bodies (``base.Body``): ``worm.WormBody`` (the
paper's overdamped worm, Example 2) and ``sheet.SheetBody`` (the contractile sheet,
Example 1). A body actuates and steps its physics and measures itself; tasks
(``crawl_env.tasks``) turn the measurements into observations, rewards and episode ends."""
