"""The paper reproduction: plan, execute (through an injected runner), claims, render, cli."""
