"""The paper's study: its cases, the validation against the paper's figures and the sensitivity studies."""
