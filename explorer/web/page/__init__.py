"""The page: trame widgets, the layout, the cards' widgets and the static assets."""
