"""Built-in controllers: pure pursuit and a sampling MPC, both on `relotamp.plan.tracking`."""
