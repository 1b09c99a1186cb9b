"""Pictures for people: field maps, run reports. OpenCV drawing only."""
