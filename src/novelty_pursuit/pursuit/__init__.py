"""The parts of novelty-pursuit (Section 4): RND's novelty, the priority queue, goal selection, pi_g's distance, rewards and policy, the pursuit itself, the bonus, the planning oracle, pi_e."""
