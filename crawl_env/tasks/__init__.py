"""The task layer: what a body is asked to do (``base.Task``), and the batch core that puts
a body and a task together (``base.TaskCore``). ``forward.Forward``: crawl along +x."""
