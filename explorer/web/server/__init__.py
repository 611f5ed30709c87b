"""Serving: the App bridge (the only writer of page state), access, the transport's guards, the
classroom, the notebook, the command line."""
