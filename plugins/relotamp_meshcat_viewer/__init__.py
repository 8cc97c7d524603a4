"""Built-in viewer "meshcat": the task, the PT-graph, the plan and its animation in
pydrake's Meshcat (served live on localhost, or exported as one self-contained HTML page).

pydrake is imported only when a viewer is created, never when the plugin is registered.
"""
