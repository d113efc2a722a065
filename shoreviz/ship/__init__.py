"""The ship's use case (seed 2): the chart as a panoramic mirror camera sees it, and the ship's
heading (and position) from matching it to the panorama (``locate``)."""
