"""The procedures of thesis section 4.4 (Recognition and Inventory steps of 4.4.1; Administration of 4.4.3) as
step-by-step guidelines, which the page shows in context at each step (Table 4.3 asked for more guidance).
`view` names the page view where each procedure runs."""

GUIDELINES = (
    {"id": "recognition", "title": "Recognition of a zone", "view": "recognition", "steps": (
        ("Place the robot", "Put the robot in front of the QR code that marks the start of the zone."),
        ("Open Recognition", "Choose Recognition in the main menu."),
        ("Frame the QR code", "Turn or move the robot until the QR code is inside the red mark on the camera view."),
        ("Detect the zone", "Press Detect zone and check that the zone shown is the one you meant."),
        ("Check the emergency stop", "Make sure the emergency stop button is released (the icon is not red)."),
        ("Start", "Press Start."),
        ("Drive along the shelves", "Drive with the pad along the path you would walk for a manual stock-take; "
         "the map and the interest points joined by lines grow as you go."),
        ("Stop at the next zone", "Bring the robot in front of the QR code of the next zone and detect it."),
        ("Finish or continue", "Finish the recognition here, or continue with the next zone."),
    )},
    {"id": "inventory", "title": "Inventory mission", "view": "inventory", "steps": (
        ("Place the robot", "Put the robot in front of the QR code of the zone where it starts."),
        ("Open Inventory", "Choose Inventory in the main menu."),
        ("Frame the QR code", "Turn or move the robot until the QR code is inside the red mark."),
        ("Detect the zone", "Press Detect zone and check that the zone shown is the one the robot stands in."),
        ("Choose the zones", "Select the zones to inventory; unselected zones are crossed, not inventoried."),
        ("Check the emergency stop", "Make sure the emergency stop button is released."),
        ("Start", "Press Start: the robot takes the inventory on its own."),
        ("Follow the progress", "The Mission block shows the zones, duration and status; Current area shows the "
         "zone being inventoried and the items found so far."),
    )},
    {"id": "manual_inventory", "title": "Manual inventory (administrators)", "view": "administration", "steps": (
        ("Identify the zone", "As for an inventory: place the robot at the zone's QR code and detect the zone."),
        ("Start", "Choose Manual inventory in Administration and press Start."),
        ("Drive", "Drive the robot with the pad; every tag read is recorded."),
        ("Finish", "Press Finish; the items appear in Reports."),
    )},
    {"id": "teleoperation", "title": "Teleoperation (administrators)", "view": "administration", "steps": (
        ("Open Teleoperation", "Choose Teleoperation in Administration; the live camera shows what the robot sees."),
        ("Drive", "Use the pad; release it to stop the robot."),
        ("Finish", "Press Finish before starting any other task."),
    )},
    {"id": "low_battery", "title": "Low battery", "view": "home", "steps": (
        ("Let the task end", "Below the low-battery level the robot refuses new tasks and ends the current one."),
        ("Charge", "Take the robot to its charger; the battery icon shows the charge."),
        ("Resume", "Start the remaining zones again once charged (Reports shows which zones were done)."),
    )},
    {"id": "emergency_stop", "title": "Emergency stop pressed", "view": "home", "steps": (
        ("Make the area safe", "Check that nobody and nothing is in the robot's way."),
        ("Release the button", "Turn the emergency stop button to release it; the icon stops being red."),
        ("Start again", "The interrupted task is in Reports; start it again from its zone's QR code."),
    )},
    {"id": "lost_robot", "title": "The robot is lost", "view": "home", "steps": (
        ("Stop", "Cancel the current task."),
        ("Go back to a QR code", "Drive the robot (teleoperation or the pad) in front of the nearest zone QR code."),
        ("Detect the zone", "Detect the zone again so the robot knows where it is, then start the task again."),
        ("Remap if it repeats", "If it keeps getting lost, check Reports > Maps: the layout may have changed and "
         "the zone may need a new recognition."),
    )},
)


def guidelines():
    """JSON-ready copy of the procedures."""
    return [{"id": g["id"], "title": g["title"], "view": g["view"],
             "steps": [{"title": title, "text": text} for title, text in g["steps"]]} for g in GUIDELINES]
