"""Pictures and animations of the mechanism: image files (:mod:`.images`, Pillow) and the
mechanism drawn without a browser (:mod:`.drawing`, matplotlib)."""
